// Speed of the thesis-style evaluation: 20 simulated recordings (2 sensors x 2 methods x 5
// repetitions, 18 deg steps and defined steps at 204.8 Hz) with gyro, Madgwick and Mahony.
// Goal: well under 2 s for all 20 on this machine (filters on all cores, std::thread).
#include <benchmark/benchmark.h>

#include "core/evaluation/evaluation.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace {

namespace ev = gimballab::core::evaluation;
namespace pr = gimballab::core::protocols;
namespace gm = gimballab::core::gimbal;

struct Session {
  pr::Protocol protocol;
  std::vector<ev::EvaluationInput> inputs;
  std::size_t samples = 0;
};

Session makeSession(const char* name) {
  Session s;
  s.protocol = *pr::findProtocol(name);
  pr::OperatorTiming timing;  // operators hold longer than the minimum: 4-8 min recordings
  timing.hold_extra_min_s = 4.0;
  timing.hold_extra_max_s = 12.0;
  for (int sensor = 1; sensor <= 2; ++sensor)
    for (int rep = 1; rep <= 5; ++rep) {
      gm::SimulationParams sp;
      sp.seed = static_cast<uint64_t>(100 * sensor + rep);
      sp.imu = gm::ImuErrors::typical(static_cast<uint64_t>(sensor));
      ev::EvaluationInput in;
      in.recording = pr::simulateProtocol(s.protocol, sp, timing).recording;
      in.sensor = "Sensor " + std::to_string(sensor);
      in.repetition = rep;
      s.samples += in.recording.n();
      s.inputs.push_back(std::move(in));
    }
  return s;
}

const std::vector<Session>& sessions() {
  static const std::vector<Session> s = {makeSession("steps18-pitch"),
                                         makeSession("defined-steps-roll")};
  return s;
}

void runAll(benchmark::State& state, ev::SectionMethod method) {
  const auto& ss = sessions();
  ev::EvaluationOptions o;
  o.sections = method;
  std::size_t samples = 0;
  for (const auto& s : ss) samples += s.samples;
  for (auto _ : state) {
    for (const auto& s : ss) {
      auto r = ev::evaluate(s.inputs, s.protocol, o);
      if (!r) {
        state.SkipWithError(r.error().message.c_str());
        return;
      }
      benchmark::DoNotOptimize(r->table.data());
    }
  }
  state.counters["recordings"] = 20;
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["minutes_per_recording"] = static_cast<double>(samples) / 20.0 / 204.8 / 60.0;
}

void BM_Evaluate20Recordings_Rest(benchmark::State& state) {
  runAll(state, ev::SectionMethod::Rest);
}
void BM_Evaluate20Recordings_Thesis(benchmark::State& state) {
  runAll(state, ev::SectionMethod::Thesis);
}

BENCHMARK(BM_Evaluate20Recordings_Rest)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Evaluate20Recordings_Thesis)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
