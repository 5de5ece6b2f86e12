// One plant tick of rcs-sim as free functions over the run's constants
// (SimModel) and the plant's state (SimData): integrate one period with the
// held command, sense the state, inject a payload step.
#pragma once

#include <cstdint>

#include "faults.hpp"
#include "options.hpp"
#include "plant.hpp"

namespace rcs_sim {

// What does not change over a run.
struct SimModel {
  int n = 0;              // joints
  int m = 0;              // inputs: n joint torques, or 2 tendon tensions
  int64_t n_steps = 0;    // plant ticks of --duration
  int64_t period_us = 1000;
  double dt_s = 1e-3;
  rcs::StepRule integrator = rcs::StepRule::RK4;
  int substeps = 10;      // steps of the rule per period
  double payload_step_kg = NAN;  // --inject-payload-step-kg
};

// The plant's state at tick k, the held command and the sensed sample of k.
struct SimData {
  int64_t k = 0;
  rcs::VecN q, qd;
  rcs::VecN u_hold;       // the command held over the period (zero-order hold)
  rcs::VecN tau_applied;  // the joint torques of the last period
  rcs::VecN q_sensed, qd_sensed, tau_sensed;
};

// The step rule and its steps per period: --integrator / --substeps, else the
// robot file's sim_integrator / sim_substeps.
rcs::StepRule run_integrator(const Options& o, const Plant& plant);
int run_substeps(const Options& o, const Plant& plant);

SimModel make_sim_model(const Options& o, const Plant& plant);
SimData make_sim_data(const SimModel& m, const rcs::VecN& q0, const rcs::VecN& qd0);

inline int64_t t_us(const SimModel& m, const SimData& d) { return d.k * m.period_us; }

// One period [k, k + 1] with the held command, d(t) at every stage time;
// the payload step first if it is due (it changes the plant). k becomes k + 1.
void step_plant(const SimModel& m, Plant& plant, FaultInjector& inj, SimData* d);

// The sensor model's sample of tick k (draws its noise).
void sense(SensorModel& sensor, SimData* d);

// The sensed sample of tick k as the firmware gets it.
StateSample sensed_sample(const SimModel& m, const SimData& d);

}  // namespace rcs_sim
