// The safety envelope's cost per actuator per tick (12 actuators, tracking a moving pose),
// against a bare clamp of the mapped value in the same run, and with the ODrive wire encoding
// added. Run: build/bin/mocap_bench_rig

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/safety_envelope.hpp"

namespace {

using namespace mocap::rig;

constexpr int kActuators = 12;
constexpr double kRate = 1000.0;

RigConfig twelve_axes() {
  RigConfig config;
  config.name = "bench-12";
  config.update_rate_hz = kRate;
  config.watchdog_periods = 100;
  TransportConfig can;
  can.name = "can0";
  can.kind = TransportKind::socketcan;
  can.interface = "vcan0";
  config.transports["can0"] = can;
  for (int i = 0; i < kActuators; ++i) {
    ActuatorConfig a;
    a.name = "axis" + std::to_string(i);
    a.source = {{"ch" + std::to_string(i), 1.0}};
    a.transport = "can0";
    a.address = i + 1;
    a.protocol = Protocol::odrive;
    a.units = Units::deg;
    a.scale = 1.0;
    a.min_position = -60.0;
    a.max_position = 60.0;
    a.max_velocity = 400.0;
    a.max_acceleration = 4000.0;
    a.deadband = 0.01;
    config.actuators.push_back(a);
  }
  return config;
}

// Source values along a slow sine per axis, precomputed so both benchmarks see the same input.
std::vector<std::vector<double>> poses(std::size_t count) {
  std::vector<std::vector<double>> out(count, std::vector<double>(kActuators));
  for (std::size_t t = 0; t < count; ++t)
    for (int i = 0; i < kActuators; ++i)
      out[t][i] = 50.0 * std::sin(2.0 * M_PI * 0.5 * (static_cast<double>(t) / kRate) + i);
  return out;
}

void BM_BareClamp(benchmark::State& state) {
  const RigConfig config = twelve_axes();
  const auto input = poses(4096);
  std::vector<ActuatorSetpoint> out(kActuators);
  std::size_t t = 0;
  for (auto _ : state) {
    const std::vector<double>& pose = input[t++ & 4095];
    for (int i = 0; i < kActuators; ++i) {
      const ActuatorConfig& a = config.actuators[i];
      out[i].position = std::clamp(a.offset + a.scale * pose[i], a.min_position, a.max_position);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kActuators);
}

SafetyEnvelope tracking_envelope(const RigConfig& config, const std::vector<double>& first) {
  SafetyEnvelope envelope(config);
  envelope.arm();
  for (int i = 0; i < 20000 && envelope.state() != EnvelopeState::tracking; ++i) {
    envelope.submit_pose(first);
    envelope.tick(1.0 / kRate);
  }
  return envelope;
}

void BM_Envelope(benchmark::State& state) {
  const RigConfig config = twelve_axes();
  const auto input = poses(4096);
  SafetyEnvelope envelope = tracking_envelope(config, input[0]);
  if (envelope.state() != EnvelopeState::tracking) state.SkipWithError("envelope never tracked");
  std::size_t t = 0;
  for (auto _ : state) {
    envelope.submit_pose(input[t++ & 4095]);
    EnvelopeOutput out = envelope.tick(1.0 / kRate);
    benchmark::DoNotOptimize(out.setpoints.data());
  }
  state.SetItemsProcessed(state.iterations() * kActuators);
}

void BM_EnvelopeAndOdriveFrames(benchmark::State& state) {
  const RigConfig config = twelve_axes();
  const auto input = poses(4096);
  SafetyEnvelope envelope = tracking_envelope(config, input[0]);
  std::vector<mocap::rig::codec::CanFrame> frames(kActuators);
  std::size_t t = 0;
  for (auto _ : state) {
    envelope.submit_pose(input[t++ & 4095]);
    const EnvelopeOutput out = envelope.tick(1.0 / kRate);
    for (int i = 0; i < kActuators; ++i)
      frames[i] = can_driver::setpoint_frame(config, config.actuators[i], out.setpoints[i]);
    benchmark::DoNotOptimize(frames.data());
  }
  state.SetItemsProcessed(state.iterations() * kActuators);
}

BENCHMARK(BM_BareClamp);
BENCHMARK(BM_Envelope);
BENCHMARK(BM_EnvelopeAndOdriveFrames);

}  // namespace

BENCHMARK_MAIN();
