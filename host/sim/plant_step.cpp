#include "plant_step.hpp"

#include <cmath>

#include "rcs/integrator.hpp"

namespace rcs_sim {

rcs::StepRule run_integrator(const Options& o, const Plant& plant) {
  rcs::StepRule r = plant.sim_integrator();
  if (!o.integrator.empty()) rcs::parse_step_rule(o.integrator, &r);  // checked by the option parser
  return r;
}

int run_substeps(const Options& o, const Plant& plant) { return o.substeps > 0 ? o.substeps : plant.sim_substeps(); }

SimModel make_sim_model(const Options& o, const Plant& plant) {
  SimModel m;
  m.n = plant.n();
  m.m = plant.num_inputs();
  m.n_steps = static_cast<int64_t>(std::ceil(o.duration * 1e6 / o.period_us - 1e-9));
  m.period_us = o.period_us;
  m.dt_s = o.period_us * 1e-6;
  m.integrator = run_integrator(o, plant);
  m.substeps = run_substeps(o, plant);
  m.payload_step_kg = o.faults.payload_step_kg;
  return m;
}

SimData make_sim_data(const SimModel& m, const rcs::VecN& q0, const rcs::VecN& qd0) {
  SimData d;
  d.q = q0;
  d.qd = qd0;
  d.u_hold = rcs::VecN::Zero(m.m);
  d.tau_applied = rcs::VecN::Zero(m.n);
  return d;
}

void step_plant(const SimModel& m, Plant& plant, FaultInjector& inj, SimData* d) {
  if (inj.take_payload_step(d->k)) plant.set_payload(m.payload_step_kg);  // --inject-payload-step-*
  const rcs::VecN u = d->u_hold;
  auto accel = [&](double t, const rcs::VecN& q, const rcs::VecN& qd) -> rcs::VecN {
    return plant.accel(t, q, qd, u);
  };
  const rcs::VecN q_start = d->q;
  rcs::integrate(m.integrator, d->q, d->qd, d->k * m.dt_s, m.dt_s, m.substeps, accel);
  d->tau_applied = plant.joint_torque(q_start, u);
  ++d->k;
}

void sense(SensorModel& sensor, SimData* d) {
  sensor.sense(d->q, d->qd, d->tau_applied, &d->q_sensed, &d->qd_sensed, &d->tau_sensed);
}

StateSample sensed_sample(const SimModel& m, const SimData& d) {
  StateSample s;
  s.seq = d.k;
  s.t_us = t_us(m, d);
  s.q = d.q_sensed;
  s.qd = d.qd_sensed;
  s.tau = d.tau_sensed;
  return s;
}

}  // namespace rcs_sim
