#pragma once
// run_plan_n<N>: a reference plan (identify.hpp) on the simulated finger,
// logged as identification reads it. Instantiated per N in experiments_<N>.cpp.

#include "experiments_impl.hpp"
#include "tendon/experiments/identify.hpp"

namespace tendon::experiments {

template <int N>
PlanRun run_plan_n(const StepSettings& st, const ReferencePlan& plan) {
  return experiments_detail::with_step_controller<N>(
      st, [&](SetupT<N> s, auto controller, const LawGain&, double, const LoopModel&) {
        using Controller = decltype(controller);
        using Scalar = typename decltype(std::declval<typename Controller::Output>().u)::Scalar;
        tendon::sim::Plant<N> plant(s.plant);
        preload(plant, s, experiments_detail::preload_twin(controller));
        PlanRun run;
        run.f_min = st.f_min;
        run.f_max = st.f_max;
        run.true_tension_min = 1e300;
        run.true_tension_max = -1e300;
        const double dt = 1.0 / st.rate_hz;
        const auto ticks = static_cast<std::int64_t>(plan.duration() * st.rate_hz + 0.5);
        run.rows.reserve(static_cast<std::size_t>(ticks));
        typename Controller::Input in;
        typename Controller::Output out;
        for (std::int64_t k = 0; k < ticks; ++k) {
          const double t = static_cast<double>(k) * dt;
          if (st.progress && k % 1000 == 0) st.progress(t, plan.duration());
          typename Controller::Reference ref;
          ref.mode = tendon::ControlMode::stiffness;
          ref.q_d = plan.q_at(t).template cast<Scalar>();
          ref.internal_tension = static_cast<Scalar>(plan.tension_at(t));
          const tendon::sim::SensorReadings<N> reading = plant.sensors();
          tendon::sim::read_sensors(reading, in);
          const tendon::ControlStatus status = experiments_detail::update_at_pose(controller, s.arms, in, ref, out);
          if (status != tendon::ControlStatus::ok && status != tendon::ControlStatus::scaled &&
              status != tendon::ControlStatus::capped)
            ++run.fault_ticks;
          plant.step(out.u.template cast<double>(), dt);
          PlanRow r;
          r.t = t;
          r.q = reading.joint_angle;
          r.q_ref = ref.q_d.template cast<double>();
          r.x = reading.actuator_position;
          r.f = reading.tension;
          r.f_true = plant.state().tension;
          r.u = out.u.template cast<double>();
          r.internal_tension = plan.tension_at(t);
          run.true_tension_min = std::min(run.true_tension_min, r.f_true.minCoeff());
          run.true_tension_max = std::max(run.true_tension_max, r.f_true.maxCoeff());
          run.rows.push_back(std::move(r));
        }
        return run;
      });
}

}  // namespace tendon::experiments
