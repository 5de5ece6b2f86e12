// rcs._core: the serial-link library (host/include/rcs) for Python, numpy in
// and out. Every joint-space argument is one state (shape (n,)) or a batch of
// N states (shape (N, n)); a batch is evaluated in one C++ loop and the result
// gets a leading N axis. Unbatched arguments are shared by every row of the
// batch. Bad shapes and NaN/inf raise ValueError naming the function and the
// argument.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "rcs/arm2.hpp"
#include "rcs/dynamics.hpp"
#include "rcs/kinematics.hpp"
#include "rcs/robot_file.hpp"
#include "rcs/serial_link.hpp"
#include "rcs/tendon.hpp"
#include "rcs/trajectory.hpp"

#include "arrays.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace rcs_py;

namespace {

// ---- serial-link manipulators ------------------------------------------------

struct Robot {
  rcs::SerialLink model;
  rcs::SerialLinkData data;
  size_t n() const { return static_cast<size_t>(model.n); }
};

rcs::DynOptions dyn_opts(bool motor_inertia, bool friction) { return rcs::DynOptions{motor_inertia, friction}; }

Out rne(Robot& r, nb::handle q, nb::handle qd, nb::handle qdd, nb::handle gravity, nb::handle fext, bool motor_inertia,
        bool friction) {
  const char* fn = "rne";
  const size_t n = r.n();
  Arg aq = get_arg(q, {n}, fn, "q"), aqd = get_arg(qd, {n}, fn, "qd"), aqdd = get_arg(qdd, {n}, fn, "qdd");
  Arg ag, aw;
  const bool has_g = !gravity.is_none(), has_w = !fext.is_none();
  if (has_g) ag = get_arg(gravity, {3}, fn, "gravity");
  if (has_w) aw = get_arg(fext, {6}, fn, "fext");
  const size_t N = batch_of(fn, {&aq, &aqd, &aqdd, has_g ? &ag : nullptr, has_w ? &aw : nullptr});
  const rcs::DynOptions opt = dyn_opts(motor_inertia, friction);
  const int ni = r.model.n;
  return map_vec(N, n, [&](size_t i) {
    const Eigen::Vector3d g = has_g ? Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(ag.row(i))) : r.model.gravity;
    const rcs::Vector6d w = has_w ? rcs::Vector6d(Eigen::Map<const rcs::Vector6d>(aw.row(i))) : rcs::Vector6d::Zero();
    return rcs::rne(r.model, r.data, vec_n(aq.row(i), ni), vec_n(aqd.row(i), ni), vec_n(aqdd.row(i), ni), g, w, opt);
  });
}

Out inertia(Robot& r, nb::handle q, bool motor_inertia) {
  Arg aq = get_arg(q, {r.n()}, "inertia", "q");
  const size_t N = batch_of("inertia", {&aq});
  const rcs::DynOptions opt = dyn_opts(motor_inertia, true);
  return map_mat(N, r.n(), r.n(), [&](size_t i) { return rcs::inertia(r.model, r.data, vec_n(aq.row(i), r.model.n), opt); });
}

Out coriolis(Robot& r, nb::handle q, nb::handle qd) {
  Arg aq = get_arg(q, {r.n()}, "coriolis", "q"), aqd = get_arg(qd, {r.n()}, "coriolis", "qd");
  const size_t N = batch_of("coriolis", {&aq, &aqd});
  return map_mat(N, r.n(), r.n(), [&](size_t i) {
    return rcs::coriolis(r.model, r.data, vec_n(aq.row(i), r.model.n), vec_n(aqd.row(i), r.model.n));
  });
}

Out gravload(Robot& r, nb::handle q, nb::handle gravity) {
  Arg aq = get_arg(q, {r.n()}, "gravload", "q"), ag;
  const bool has_g = !gravity.is_none();
  if (has_g) ag = get_arg(gravity, {3}, "gravload", "gravity");
  const size_t N = batch_of("gravload", {&aq, has_g ? &ag : nullptr});
  return map_vec(N, r.n(), [&](size_t i) {
    const Eigen::Vector3d g = has_g ? Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(ag.row(i))) : r.model.gravity;
    return rcs::gravload(r.model, r.data, vec_n(aq.row(i), r.model.n), g);
  });
}

Out friction(Robot& r, nb::handle qd) {
  Arg a = get_arg(qd, {r.n()}, "friction", "qd");
  return map_vec(batch_of("friction", {&a}), r.n(), [&](size_t i) { return rcs::friction(r.model, vec_n(a.row(i), r.model.n)); });
}

Out accel(Robot& r, nb::handle q, nb::handle qd, nb::handle torque, bool motor_inertia, bool friction) {
  const char* fn = "accel";
  Arg aq = get_arg(q, {r.n()}, fn, "q"), aqd = get_arg(qd, {r.n()}, fn, "qd"), at = get_arg(torque, {r.n()}, fn, "torque");
  const size_t N = batch_of(fn, {&aq, &aqd, &at});
  const rcs::DynOptions opt = dyn_opts(motor_inertia, friction);
  const int ni = r.model.n;
  return map_vec(N, r.n(), [&](size_t i) {
    return rcs::accel(r.model, r.data, vec_n(aq.row(i), ni), vec_n(aqd.row(i), ni), vec_n(at.row(i), ni), opt);
  });
}

Out fkine(Robot& r, nb::handle q) {
  Arg aq = get_arg(q, {r.n()}, "fkine", "q");
  return map_mat(batch_of("fkine", {&aq}), 4, 4, [&](size_t i) { return rcs::fkine(r.model, r.data, vec_n(aq.row(i), r.model.n)); });
}

Out jacob0(Robot& r, nb::handle q) {
  Arg aq = get_arg(q, {r.n()}, "jacob0", "q");
  return map_mat(batch_of("jacob0", {&aq}), 6, r.n(), [&](size_t i) { return rcs::jacob0(r.model, r.data, vec_n(aq.row(i), r.model.n)); });
}

Out jacobe(Robot& r, nb::handle q) {
  Arg aq = get_arg(q, {r.n()}, "jacobe", "q");
  return map_mat(batch_of("jacobe", {&aq}), 6, r.n(), [&](size_t i) { return rcs::jacobe(r.model, r.data, vec_n(aq.row(i), r.model.n)); });
}

Out manipulability(Robot& r, nb::handle q) {
  Arg aq = get_arg(q, {r.n()}, "manipulability", "q");
  const size_t N = batch_of("manipulability", {&aq});
  OutBuf o = new_out(N, {});
  for (size_t i = 0; i < (N ? N : 1); ++i) o.p[i] = rcs::manipulability(r.model, vec_n(aq.row(i), r.model.n));
  return o.arr;
}

// Returns (q, success, iterations, residual, reason); batched: arrays and a list.
nb::tuple ikine(Robot& r, nb::handle T, nb::handle q0, double tol, int ilimit, nb::handle mask, bool joint_limits,
                int restarts, unsigned seed) {
  const char* fn = "ikine";
  Arg aT = get_arg(T, {4, 4}, fn, "T"), aq0, am;
  const bool has_q0 = !q0.is_none(), has_m = !mask.is_none();
  if (has_q0) aq0 = get_arg(q0, {r.n()}, fn, "q0");
  if (has_m) am = get_arg(mask, {6}, fn, "mask");
  if (!(tol > 0)) bad(fn, "tol must be > 0");
  if (ilimit < 1) bad(fn, "ilimit must be >= 1");
  if (restarts < 0) bad(fn, "restarts must be >= 0");
  const size_t N = batch_of(fn, {&aT, has_q0 ? &aq0 : nullptr, has_m ? &am : nullptr});
  OutBuf q = new_out(N, {r.n()}), res = new_out(N, {});
  std::vector<bool> ok;
  std::vector<int> iters;
  std::vector<std::string> why;
  for (size_t i = 0; i < (N ? N : 1); ++i) {
    rcs::IkineOptions o;
    if (has_q0) o.q0 = vec_n(aq0.row(i), r.model.n);
    if (has_m) o.mask = Eigen::Map<const rcs::Vector6d>(am.row(i));
    o.tol = tol, o.max_iter = ilimit, o.joint_limits = joint_limits, o.restarts = restarts, o.seed = seed;
    const rcs::IkineResult s = rcs::ikine(r.model, mat4(aT.row(i)), o);
    put_vec(q.p + i * q.size, s.q);
    res.p[i] = s.residual;
    ok.push_back(s.success), iters.push_back(s.iterations), why.push_back(s.reason);
  }
  if (!N) return nb::make_tuple(q.arr, bool(ok[0]), iters[0], res.p[0], why[0]);
  nb::object np = nb::module_::import_("numpy");
  nb::list okl, itl;
  for (size_t i = 0; i < N; ++i) okl.append(bool(ok[i])), itl.append(iters[i]);
  return nb::make_tuple(q.arr, np.attr("array")(okl, "dtype"_a = "bool"), np.attr("array")(itl), res.arr, why);
}

// Returns (t, q, qd, success, reason, accel_calls). torque: None (zero), a
// constant (n,), or a callable torque(t, q, qd) -> (n,).
nb::tuple fdyn(Robot& r, double T, nb::handle q0, nb::handle torque, nb::handle qd0, const std::string& solver, double dt,
               double rtol, double atol, double max_step, bool motor_inertia, bool friction) {
  const char* fn = "fdyn";
  if (!std::isfinite(T) || T <= 0) bad(fn, "T must be a finite time > 0");
  Arg aq0 = get_arg(q0, {r.n()}, fn, "q0"), aqd0, atau;
  if (aq0.batched) bad(fn, "q0 must be one state (n,)");
  const int n = r.model.n;
  rcs::VecN qd = rcs::VecN::Zero(n);
  if (!qd0.is_none()) {
    aqd0 = get_arg(qd0, {r.n()}, fn, "qd0");
    if (aqd0.batched) bad(fn, "qd0 must be one state (n,)");
    qd = vec_n(aqd0.p, n);
  }
  rcs::TorqueFn tf;
  if (!torque.is_none()) {
    if (PyCallable_Check(torque.ptr())) {
      nb::object cb = nb::borrow(torque);
      tf = [cb, n](double t, const rcs::VecN& q, const rcs::VecN& v) {
        OutBuf qa = new_out(0, {size_t(n)}), va = new_out(0, {size_t(n)});
        put_vec(qa.p, q), put_vec(va.p, v);
        nb::object res = cb(t, qa.arr, va.arr);
        Arg a = get_arg(res, {size_t(n)}, "fdyn", "torque(t, q, qd)");
        if (a.batched) bad("fdyn", "torque(t, q, qd) must return one vector (n,)");
        return vec_n(a.p, n);
      };
    } else {
      atau = get_arg(torque, {r.n()}, fn, "Q");
      if (atau.batched) bad(fn, "Q must be a callable or one torque vector (n,)");
      const rcs::VecN c = vec_n(atau.p, n);
      tf = [c](double, const rcs::VecN&, const rcs::VecN&) { return c; };
    }
  }
  rcs::FdynOptions o;
  if (solver == "RK45") o.integrator = rcs::Integrator::RK45;
  else if (solver == "RK4") o.integrator = rcs::Integrator::RK4;
  else bad(fn, "solver must be 'RK45' or 'RK4', not '" + solver + "'");
  if (!(dt > 0)) bad(fn, "dt must be > 0");
  o.step = dt, o.rtol = rtol, o.atol = atol, o.max_step = max_step, o.dyn = dyn_opts(motor_inertia, friction);
  const rcs::FdynResult s = rcs::fdyn(r.model, T, vec_n(aq0.p, n), qd, tf, o);
  const size_t K = s.t.size();
  OutBuf t = new_out(K, {}), q = new_out(K, {r.n()}), v = new_out(K, {r.n()});
  for (size_t k = 0; k < K; ++k) {
    t.p[k] = s.t[k];
    put_vec(q.p + k * r.n(), s.q[k]);
    put_vec(v.p + k * r.n(), s.qd[k]);
  }
  return nb::make_tuple(t.arr, q.arr, v.arr, s.success, s.reason, s.accel_calls);
}

// ---- trajectories ----------------------------------------------------------------

Eigen::VectorXd as_vecx(nb::handle h, size_t n, const char* fn, const char* name) {
  Arg a = get_arg(h, {n}, fn, name);
  if (a.batched) bad(fn, std::string(name) + " must be one vector");
  return Eigen::Map<const Eigen::VectorXd>(a.p, n);
}

size_t length_of(nb::handle h, const char* fn, const char* name) {
  static nb::handle asarray = numpy_fn("asarray");
  nb::object arr = asarray(h, "dtype"_a = "float64");
  const size_t nd = nb::cast<size_t>(arr.attr("ndim"));
  if (nd != 1) bad(fn, std::string(name) + " must be a vector");
  return nb::cast<size_t>(arr.attr("size"));
}

std::vector<double> times(nb::handle t, const char* fn) {
  Arg a = get_arg(t, {}, fn, "t");
  if (!a.batched) bad(fn, "t must be a number of steps or a vector of times");
  return std::vector<double>(a.p, a.p + a.rows);
}

// (t, q, qd, qdd)
nb::tuple jtraj(nb::handle q0, nb::handle qf, nb::handle t, nb::handle qd0, nb::handle qd1) {
  const char* fn = "jtraj";
  const size_t n = length_of(q0, fn, "q0");
  const Eigen::VectorXd a = as_vecx(q0, n, fn, "q0"), b = as_vecx(qf, n, fn, "qf");
  const Eigen::VectorXd v0 = qd0.is_none() ? Eigen::VectorXd() : as_vecx(qd0, n, fn, "qd0");
  const Eigen::VectorXd v1 = qd1.is_none() ? Eigen::VectorXd() : as_vecx(qd1, n, fn, "qd1");
  rcs::JTraj j;
  try {
    if (nb::isinstance<nb::int_>(t)) j = rcs::jtraj(a, b, nb::cast<int>(t), v0, v1);
    else j = rcs::jtraj(a, b, times(t, fn), v0, v1);
  } catch (std::invalid_argument& e) {
    bad(fn, e.what());
  }
  const size_t K = j.t.size();
  OutBuf tt = new_out(K, {}), q = new_out(K, {n}), qd = new_out(K, {n}), qdd = new_out(K, {n});
  for (size_t k = 0; k < K; ++k) tt.p[k] = j.t[k];
  put_mat(q.p, j.q), put_mat(qd.p, j.qd), put_mat(qdd.p, j.qdd);
  return nb::make_tuple(tt.arr, q.arr, qd.arr, qdd.arr);
}

Out ctraj(nb::handle T0, nb::handle T1, nb::handle t) {
  const char* fn = "ctraj";
  Arg a = get_arg(T0, {4, 4}, fn, "T0"), b = get_arg(T1, {4, 4}, fn, "T1");
  if (a.batched || b.batched) bad(fn, "T0 and T1 must be single 4x4 transforms");
  std::vector<Eigen::Matrix4d> path;
  try {
    if (nb::isinstance<nb::int_>(t)) path = rcs::ctraj(mat4(a.p), mat4(b.p), nb::cast<int>(t));
    else path = rcs::ctraj(mat4(a.p), mat4(b.p), times(t, fn));
  } catch (std::invalid_argument& e) {
    bad(fn, e.what());
  }
  OutBuf o = new_out(path.size(), {4, 4});
  for (size_t k = 0; k < path.size(); ++k) put_mat(o.p + 16 * k, path[k]);
  return o.arr;
}

// ---- the two-link arm ------------------------------------------------------------

struct Arm2 {
  rcs::Arm2Model model;
};

Eigen::Vector2d v2(const double* p) { return Eigen::Vector2d(p[0], p[1]); }

// ---- the tendon robot --------------------------------------------------------------

struct XJoint {
  rcs::XJointRobot model;
  size_t n() const { return static_cast<size_t>(model.n); }
};

rcs::XVec xvec(const double* p, int n) { return Eigen::Map<const Eigen::VectorXd>(p, n); }

nb::list roots_list(const rcs::Roots& r) {
  nb::list l;
  for (const auto& z : r) l.append(nb::steal(PyComplex_FromDoubles(z.real(), z.imag())));
  return l;
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "C++ core of rcs (host/src): use the classes through rcs.load().";

  nb::class_<Robot>(m, "SerialLink", "A serial-link manipulator (model = serial_dh robot file).")
      .def("__init__", [](Robot* r, const std::string& path, bool strict_inertia) {
            rcs::SerialLink model = rcs::load_serial_link_file(path, rcs::LoadOptions{strict_inertia});
            new (r) Robot{std::move(model), {}};
          }, "path"_a, "strict_inertia"_a = false, "Loads a model = serial_dh robot file (use rcs.load).")
      .def_prop_ro("name", [](const Robot& r) { return r.model.name; }, "The robot file's `robot` name.")
      .def_prop_ro("n", [](const Robot& r) { return r.model.n; }, "Number of joints.")
      .def_prop_ro("gravity", [](const Robot& r) { return std::vector<double>(r.model.gravity.data(), r.model.gravity.data() + 3); },
                   "World-frame gravity vector, m/s^2.")
      .def_prop_ro("qlim", [](const Robot& r) {
            OutBuf o = new_out(0, {2, r.n()});
            put_vec(o.p, r.model.qlim_min()), put_vec(o.p + r.n(), r.model.qlim_max());
            return o.arr;
          }, "Joint limits, shape (2, n): row 0 the minimum, row 1 the maximum (rad or m).")
      .def_prop_ro("poses", [](const Robot& r) {
            nb::dict d;
            for (const auto& [k, v] : r.model.poses) {
              OutBuf o = new_out(0, {r.n()});
              put_vec(o.p, v);
              d[k.c_str()] = o.arr;
            }
            return d;
          }, "Named poses of the robot file (qz, qr, ...), name -> (n,) array.")
      .def_prop_ro("warnings", [](const Robot& r) { return r.model.warnings; }, "Load findings that did not stop the load.")
      .def("rne", &rne, "q"_a, "qd"_a, "qdd"_a, "gravity"_a = nb::none(), "fext"_a = nb::none(), "motor_inertia"_a = true,
           "friction"_a = true,
           "Inverse dynamics by recursive Newton-Euler: tau = M qdd + C qd + G + F(qd) + J^T fext.\n\n"
           "q, qd, qdd: (n,) or (N, n). gravity: (3,) world frame (default the robot's). fext: (6,) [f; m] the\n"
           "end effector exerts, in frame n. Returns (n,) or (N, n) joint torques/forces.")
      .def("inertia", &inertia, "q"_a, "motor_inertia"_a = true,
           "Joint-space inertia matrix M(q) (CRBA), with G^2 Jm on the diagonal unless motor_inertia=False.\n"
           "q: (n,) or (N, n). Returns (n, n) or (N, n, n).")
      .def("coriolis", &coriolis, "q"_a, "qd"_a,
           "Coriolis matrix C(q, qd) (Christoffel form, C qd = rne(q, qd, 0) - gravload(q)). Returns (n, n) or (N, n, n).")
      .def("gravload", &gravload, "q"_a, "gravity"_a = nb::none(),
           "Gravity load G(q) = rne(q, 0, 0) without friction. q: (n,) or (N, n). Returns (n,) or (N, n).")
      .def("friction", &friction, "qd"_a, "Joint friction F(qd) = G^2 B qd + |G| Tc (link side). Returns (n,) or (N, n).")
      .def("accel", &accel, "q"_a, "qd"_a, "torque"_a, "motor_inertia"_a = true, "friction"_a = true,
           "Forward dynamics qdd = M^-1 (torque - C qd - G - F(qd)). Arguments (n,) or (N, n); returns (n,) or (N, n).")
      .def("fkine", &fkine, "q"_a,
           "End-effector pose base A1(q1)..An(qn) tool as a 4x4 homogeneous transform. q: (n,) or (N, n);\n"
           "returns (4, 4) or (N, 4, 4) (the toolbox returns SE3; its .A is this array).")
      .def("jacob0", &jacob0, "q"_a, "World-frame Jacobian, rows [v; omega]. Returns (6, n) or (N, 6, n).")
      .def("jacobe", &jacobe, "q"_a, "End-effector-frame Jacobian. Returns (6, n) or (N, 6, n).")
      .def("manipulability", &manipulability, "q"_a, "Yoshikawa's sqrt(det(J0 J0^T)). Returns a float or (N,).")
      .def("_zero_friction", [](Robot& r, bool coulomb, bool viscous) {
            for (int j = 0; j < r.model.n; ++j) {
              rcs::Link& l = r.model.links[static_cast<size_t>(j)];
              if (viscous) l.B = 0;
              if (coulomb) l.Tc_pos = l.Tc_neg = 0;
            }
            rcs::finalize(r.model);
          }, "coulomb"_a, "viscous"_a)
      .def("_ikine", &ikine, "T"_a, "q0"_a = nb::none(), "tol"_a = 1e-10, "ilimit"_a = 500, "mask"_a = nb::none(),
           "joint_limits"_a = true, "restarts"_a = 0, "seed"_a = 1u)
      .def("_fdyn", &fdyn, "T"_a, "q0"_a, "Q"_a = nb::none(), "qd0"_a = nb::none(), "solver"_a = "RK45", "dt"_a = 1e-3,
           "rtol"_a = 1e-8, "atol"_a = 1e-10, "max_step"_a = 0.0, "motor_inertia"_a = true, "friction"_a = true);

  m.def("_model_kind", [](const std::string& path) {
    const rcs::RobotFile f = rcs::load_robot_file(path);
    return f.has("model") ? f.string("model") : std::string();
  });

  m.def("_jtraj", &jtraj, "q0"_a, "qf"_a, "t"_a, "qd0"_a = nb::none(), "qd1"_a = nb::none());
  m.def("ctraj", &ctraj, "T0"_a, "T1"_a, "t"_a,
        "Cartesian straight-line path from T0 to T1 (4x4 each), orientation by slerp. t: a number of steps\n"
        "(the path parameter follows a trapezoidal profile, as the toolbox) or a vector of path fractions in\n"
        "[0, 1]. Returns (len(t), 4, 4).");

  nb::class_<Arm2>(m, "Arm2", "The two-link planar arm (model = planar2r robot file), gravity along -y.")
      .def("__init__", [](Arm2* a, const std::string& path) {
            rcs::Arm2Model model = rcs::load_arm2(rcs::load_robot_file(path));
            new (a) Arm2{model};
          }, "path"_a, "Loads a model = planar2r robot file (use rcs.load).")
      .def_prop_ro("name", [](const Arm2& a) { return a.model.robot; })
      .def_prop_ro("n", [](const Arm2&) { return 2; })
      .def("inertia", [](const Arm2& a, nb::handle q) {
            Arg aq = get_arg(q, {2}, "inertia", "q");
            return map_mat(batch_of("inertia", {&aq}), 2, 2, [&](size_t i) { return rcs::inertia(a.model, v2(aq.row(i))); });
          }, "q"_a, "Inertia matrix H(q). q: (2,) or (N, 2); returns (2, 2) or (N, 2, 2).")
      .def("gravload", [](const Arm2& a, nb::handle q) {
            Arg aq = get_arg(q, {2}, "gravload", "q");
            return map_vec(batch_of("gravload", {&aq}), 2, [&](size_t i) { return rcs::gravity(a.model, v2(aq.row(i))); });
          }, "q"_a, "Gravity torque g(q). Returns (2,) or (N, 2).")
      .def("bias", [](const Arm2& a, nb::handle q, nb::handle qd) {
            Arg aq = get_arg(q, {2}, "bias", "q"), av = get_arg(qd, {2}, "bias", "qd");
            return map_vec(batch_of("bias", {&aq, &av}), 2, [&](size_t i) { return rcs::bias(a.model, v2(aq.row(i)), v2(av.row(i))); });
          }, "q"_a, "qd"_a, "h(q, qd) = C(q, qd) qd + g(q), eq. (1). Returns (2,) or (N, 2).")
      .def("friction", [](const Arm2& a, nb::handle qd) {
            Arg av = get_arg(qd, {2}, "friction", "qd");
            return map_vec(batch_of("friction", {&av}), 2, [&](size_t i) { return rcs::friction(a.model, v2(av.row(i))); });
          }, "qd"_a, "Friction torque viscous qd + coulomb tanh(qd / scale). Returns (2,) or (N, 2).")
      .def("rne", [](const Arm2& a, nb::handle q, nb::handle qd, nb::handle qdd) {
            Arg aq = get_arg(q, {2}, "rne", "q"), av = get_arg(qd, {2}, "rne", "qd"), aa = get_arg(qdd, {2}, "rne", "qdd");
            return map_vec(batch_of("rne", {&aq, &av, &aa}), 2, [&](size_t i) {
              const Eigen::Vector2d q2 = v2(aq.row(i)), qd2 = v2(av.row(i));
              return Eigen::Vector2d(rcs::inertia(a.model, q2) * v2(aa.row(i)) + rcs::bias(a.model, q2, qd2) + rcs::friction(a.model, qd2));
            });
          }, "q"_a, "qd"_a, "qdd"_a, "Inverse dynamics tau = H qdd + h + tau_f, eq. (1). Returns (2,) or (N, 2).")
      .def("accel", [](const Arm2& a, nb::handle q, nb::handle qd, nb::handle torque) {
            Arg aq = get_arg(q, {2}, "accel", "q"), av = get_arg(qd, {2}, "accel", "qd"), at = get_arg(torque, {2}, "accel", "torque");
            return map_vec(batch_of("accel", {&aq, &av, &at}), 2, [&](size_t i) {
              return rcs::fdyn_accel(a.model, v2(aq.row(i)), v2(av.row(i)), v2(at.row(i)), Eigen::Vector2d::Zero());
            });
          }, "q"_a, "qd"_a, "torque"_a, "Forward dynamics qdd = H^-1 (torque - tau_f - h), eq. (2). Returns (2,) or (N, 2).")
      .def("fkine", [](const Arm2& a, nb::handle q) {
            Arg aq = get_arg(q, {2}, "fkine", "q");
            return map_vec(batch_of("fkine", {&aq}), 2, [&](size_t i) { return rcs::fkine_tip(a.model, v2(aq.row(i))); });
          }, "q"_a, "Tip position (x, y), m. Returns (2,) or (N, 2).")
      .def("ikine", [](const Arm2& a, double x, double y, bool elbow_positive) -> nb::object {
            Eigen::Vector2d q;
            if (!std::isfinite(x) || !std::isfinite(y)) bad("ikine", "x and y must be finite");
            if (!rcs::ikine_tip(a.model, x, y, elbow_positive, &q)) return nb::none();
            OutBuf o = new_out(0, {2});
            put_vec(o.p, q);
            return o.arr;
          }, "x"_a, "y"_a, "elbow_positive"_a = true, "Closed-form tip inverse kinematics: (2,) joint angles, or None out of reach.");

  nb::class_<XJoint>(m, "XJoint", "The under-actuated tendon-driven X-joint robot (model = xjoint robot file).")
      .def("__init__", [](XJoint* x, const std::string& path, int n) {
            rcs::XJointRobot model = rcs::load_xjoint_file(path);
            if (n > 0) model = rcs::with_num_joints(model, n);
            new (x) XJoint{model};
          }, "path"_a, "n"_a = 0, "Loads a model = xjoint robot file; n > 0 overrides its number of joints (use rcs.load).")
      .def_prop_ro("name", [](const XJoint& x) { return x.model.name; })
      .def_prop_ro("n", [](const XJoint& x) { return x.model.n; })
      .def_prop_ro("pulley_radius", [](const XJoint& x) { return x.model.r; }, "Pulley radius r, m.")
      .def("inertia", [](const XJoint& x, nb::handle alpha) {
            Arg a = get_arg(alpha, {x.n()}, "inertia", "alpha");
            return map_mat(batch_of("inertia", {&a}), x.n(), x.n(), [&](size_t i) { return rcs::mass_matrix(x.model, xvec(a.row(i), x.model.n)); });
          }, "alpha"_a, "Mass matrix M(alpha) of eq. (1). Returns (n, n) or (N, n, n).")
      .def("tendon_matrix", [](const XJoint& x, nb::handle alpha) {
            Arg a = get_arg(alpha, {x.n()}, "tendon_matrix", "alpha");
            return map_mat(batch_of("tendon_matrix", {&a}), x.n(), 2, [&](size_t i) { return rcs::tendon_matrix(x.model, xvec(a.row(i), x.model.n)); });
          }, "alpha"_a, "Z(alpha) = -(dl/dalpha)^T, columns [left, right]. Returns (n, 2) or (N, n, 2).")
      .def("accel", [](const XJoint& x, nb::handle alpha, nb::handle alpha_dot, nb::handle f) {
            Arg a = get_arg(alpha, {x.n()}, "accel", "alpha"), v = get_arg(alpha_dot, {x.n()}, "accel", "alpha_dot"),
                t = get_arg(f, {2}, "accel", "f");
            return map_vec(batch_of("accel", {&a, &v, &t}), x.n(), [&](size_t i) {
              return rcs::forward_dynamics(x.model, xvec(a.row(i), x.model.n), xvec(v.row(i), x.model.n), rcs::Tension(t.row(i)[0], t.row(i)[1]));
            });
          }, "alpha"_a, "alpha_dot"_a, "f"_a,
          "Forward dynamics of eq. (1), alpha_ddot = M^-1 (Z f - f_r - c - g); f = [f_L, f_R] >= 0, N.")
      .def("statics", [](const XJoint& x, nb::handle f, nb::handle guess) {
            Arg t = get_arg(f, {2}, "statics", "f");
            if (t.batched) bad("statics", "f must be one tension pair (2,)");
            rcs::XVec g;
            if (!guess.is_none()) {
              Arg ga = get_arg(guess, {x.n()}, "statics", "guess");
              g = xvec(ga.p, x.model.n);
            }
            const rcs::XJointStatic s = rcs::static_equilibrium(x.model, rcs::Tension(t.p[0], t.p[1]), g);
            OutBuf o = new_out(0, {x.n()});
            put_vec(o.p, s.alpha);
            return nb::make_tuple(o.arr, s.converged, s.stable, s.iterations, s.residual);
          }, "f"_a, "guess"_a = nb::none(),
          "Static equilibrium g(alpha) = Z(alpha) f by Newton: (alpha, converged, stable, iterations, residual_nm).")
      .def("step", [](const XJoint& x, nb::handle f0, nb::handle f1, double t_end, double dt, int every) {
            Arg a = get_arg(f0, {2}, "step", "f0"), b = get_arg(f1, {2}, "step", "f1");
            if (!(t_end > 0) || !(dt > 0) || every < 1) bad("step", "t_end and dt must be > 0, every >= 1");
            const rcs::XJointStep s = rcs::step_experiment(x.model, rcs::Tension(a.p[0], a.p[1]), rcs::Tension(b.p[0], b.p[1]), t_end, dt, every);
            const size_t K = s.series.size(), n = x.n();
            OutBuf t = new_out(K, {}), al = new_out(K, {n}), ad = new_out(K, {n});
            for (size_t k = 0; k < K; ++k) {
              t.p[k] = s.series[k].t;
              put_vec(al.p + k * n, s.series[k].alpha), put_vec(ad.p + k * n, s.series[k].alpha_dot);
            }
            OutBuf st = new_out(0, {n}), ss = new_out(0, {n});
            put_vec(st.p, s.alpha_start), put_vec(ss.p, s.alpha_steady);
            return nb::make_tuple(t.arr, al.arr, ad.arr, st.arr, ss.arr, s.alpha1_min, s.t_alpha1_min);
          }, "f0"_a, "f1"_a, "t_end"_a, "dt"_a, "every"_a)
      .def("zeros", [](const XJoint& x, nb::handle f0) {
            Arg a = get_arg(f0, {2}, "zeros", "f0");
            const rcs::ZerosAnalysis z = rcs::analyze_zeros(x.model, rcs::Tension(a.p[0], a.p[1]));
            OutBuf al = new_out(0, {x.n()});
            put_vec(al.p, z.alpha0);
            nb::list outs;
            for (const auto& o : z.outputs)
              outs.append(nb::make_tuple(o.output, roots_list(o.zeros[0]), roots_list(o.zeros[1]), o.minimum_phase));
            return nb::make_tuple(al.arr, roots_list(z.poles), outs);
          }, "f0"_a);

}
