// Simulator benchmark (SPEC 7, `sim`): physics + controller + collision throughput as a
// real-time factor, depth-sensor frame time in the dense forest, and a lockstep mission tick
// (physics at 1 kHz, depth at 15 Hz, 20 Hz ticks) without the other services. One thread.
#include "trustfly/bench/report.hpp"
#include "trustfly/simulator/forest_generator.hpp"
#include "trustfly/common/prng.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

using namespace trustfly;
using namespace trustfly::simulator;

namespace {

// CPU time of this thread [s]: immune to preemption on a shared machine (the wall-clock
// percentiles include time other processes held the core).
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// 2 m/s straight line along +x at 1.2 m for `pieces` seconds (degree-1 pieces).
Trajectory cruise(double t0, const Eigen::Vector3d& p0, int pieces) {
  std::vector<PolynomialPiece> out;
  for (int i = 0; i < pieces; ++i) {
    PolynomialPiece piece;
    piece.duration_s = 1.0;
    piece.coeffs_W.col(0) = p0 + Eigen::Vector3d(2.0 * i, 0.0, 0.0);
    piece.coeffs_W.col(1) = Eigen::Vector3d(2.0, 0.0, 0.0);
    out.push_back(piece);
  }
  return Trajectory(t0, out);
}

double physicsRealtimeFactor(const ForestWorld& world, bool with_collision, int steps) {
  SimulatorConfig config;
  config.check_ground_contact = with_collision;
  ForestWorld w = with_collision ? world : ForestWorld{};
  Simulator sim(config, w);
  sim.setTrajectory(cruise(0.0, config.start_position_W, 30));
  const double t0 = bench::nowSeconds();
  for (int i = 0; i < steps; ++i) sim.step();
  const double wall = bench::nowSeconds() - t0;
  return sim.time() / wall;
}

}  // namespace

int main(int argc, char** argv) {
  bench::Report report("sim");
  const ForestWorld dense = generateForest(ForestDensity::kDense, 1);

  // Physics + controller (+ FCL collision every step), 20 s of sim time per run, 5 runs.
  std::vector<double> rtf_full, rtf_bare;
  for (int run = 0; run < 5; ++run) {
    rtf_full.push_back(physicsRealtimeFactor(dense, true, 20000));
    rtf_bare.push_back(physicsRealtimeFactor(dense, false, 20000));
  }
  const double rtf = bench::median(rtf_full);
  report.metric("physics_realtime_factor", rtf);
  report.metric("physics_steps_per_s", rtf * 1000.0);
  report.metric("physics_no_collision_realtime_factor", bench::median(rtf_bare));
  report.metric("physics_realtime_factor_min", bench::percentile(rtf_full, 0.0));
  report.row({{"case", "physics+controller+FCL, dense, 1 kHz"},
              {"value", bench::Report::fmt(rtf, 0) + "x real time"}});
  report.row({{"case", "physics+controller only"},
              {"value", bench::Report::fmt(bench::median(rtf_bare), 0) + "x real time"}});

  // Depth frames in the dense forest along the corridor, random headings (level camera).
  for (const bool tilt : {false, true}) {
    DepthSensorConfig sc;
    sc.follow_body_tilt = tilt;
    DepthSensor sensor(sc);
    DepthFrame frame;
    Prng rng(5);
    std::vector<double> ms, cpu_ms;
    double points = 0.0;
    for (int i = 0; i < 400; ++i) {
      const Eigen::Vector3d p(rng.uniform(3.0, 67.0), rng.uniform(-9.0, 9.0),
                              rng.uniform(0.5, 2.5));
      const Eigen::Quaterniond q(
          Eigen::AngleAxisd(rng.uniform(-3.14, 3.14), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rng.uniform(-0.2, 0.2), Eigen::Vector3d::UnitY()));
      const double t0 = bench::nowSeconds();
      const double c0 = threadCpuSeconds();
      sensor.capture(dense, p, q, 0.0, &frame);
      cpu_ms.push_back(1e3 * (threadCpuSeconds() - c0));
      ms.push_back(1e3 * (bench::nowSeconds() - t0));
      points += static_cast<double>(frame.points_W.size());
    }
    const std::string prefix = tilt ? "sensor_tilt_frame_ms" : "sensor_frame_ms";
    report.metric(prefix + "_p50", bench::median(ms));
    report.metric(prefix + "_p99", bench::percentile(ms, 99.0));
    report.metric(prefix + "_cpu_p50", bench::median(cpu_ms));
    report.metric(prefix + "_cpu_p99", bench::percentile(cpu_ms, 99.0));
    report.row({{"case", std::string("depth frame 160x96, dense, ") +
                             (tilt ? "body-tilt camera" : "level camera")},
                {"value", bench::Report::fmt(bench::median(ms), 3) + " ms p50, " +
                              bench::Report::fmt(bench::percentile(ms, 99.0), 3) + " ms p99 (cpu " +
                              bench::Report::fmt(bench::percentile(cpu_ms, 99.0), 3) + "), " +
                              bench::Report::fmt(points / 400.0, 0) + " points"}});
  }

  // Naive reference: every ray against every tree (a few frames only).
  {
    DepthSensorConfig sc;
    DepthSensor sensor(sc);
    std::vector<double> ms;
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector3d p(10.0 + 10.0 * i, 0.0, 1.2);
      Eigen::Vector3d o;
      Eigen::Quaterniond q;
      sensor.cameraPose(p, Eigen::Quaterniond::Identity(), &o, &q);
      const double t0 = bench::nowSeconds();
      int hits = 0;
      for (int v = 0; v < sc.height_px; ++v) {
        for (int u = 0; u < sc.width_px; ++u) {
          RayHit hit;
          hits += DepthSensor::castBruteForce(dense, o, q * sensor.rayDirection_C(u, v),
                                              sc.max_range_m, &hit);
        }
      }
      ms.push_back(1e3 * (bench::nowSeconds() - t0) + 0.0 * hits);
    }
    report.metric("naive_sensor_frame_ms_p50", bench::median(ms));
  }

  // Lockstep mission: 20 Hz ticks of 50 physics steps, a depth frame whenever 1/15 s of sim time
  // has passed, a state read each tick; 30 s of sim time per run, 3 runs.
  std::vector<double> rtf_mission, tick_ms;
  for (int run = 0; run < 3; ++run) {
    SimulatorConfig config;
    Simulator sim(config, dense);
    sim.setTrajectory(cruise(0.0, config.start_position_W, 30));
    DepthFrame frame;
    double next_frame = 0.0;
    const double t0 = bench::nowSeconds();
    for (int tick = 0; tick < 600; ++tick) {
      const double tick0 = bench::nowSeconds();
      for (int i = 0; i < 50; ++i) sim.step();
      if (sim.time() >= next_frame) {
        sim.captureDepth(&frame);
        next_frame += 1.0 / 15.0;
      }
      const SimulatorState s = sim.state();
      (void)s;
      sim.takeCollisionEvents();
      tick_ms.push_back(1e3 * (bench::nowSeconds() - tick0));
    }
    rtf_mission.push_back(sim.time() / (bench::nowSeconds() - t0));
  }
  report.metric("lockstep_sim_realtime_factor", bench::median(rtf_mission));
  report.metric("lockstep_tick_ms_p99", bench::percentile(tick_ms, 99.0));
  report.row(
      {{"case", "lockstep 20 Hz tick (50 steps + depth at 15 Hz), dense"},
       {"value", bench::Report::fmt(bench::median(rtf_mission), 0) + "x real time, tick p99 " +
                     bench::Report::fmt(bench::percentile(tick_ms, 99.0), 3) + " ms"}});
  return report.finish(argc, argv);
}
