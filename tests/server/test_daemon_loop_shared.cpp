// Shared data: mocapd serving a CMU kick (10_01) in loop mode under loop = "auto" (issue #25:
// "served by mocapd in loop mode, streamed at any rate"). 10_01 has no recorded window around
// its kick that closes, so its cycle closes through a synthesised transition. Checked over
// three cycles against the raw recording, read here with the motion library: the kick is
// there every cycle (peak foot speed and height), nothing jumps at the seams or in the
// transition, and a SUBSCRIBE at an odd rate streams the same continuous loop.
// Skipped when the shared data directory is absent.

#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"
#include "shared_data.hpp"

namespace mocap::test {
namespace {

constexpr double kFps = 120.0;  // CMU clips; mocapd's default clip fps
constexpr const char* kClip = "kick";
constexpr std::array<const char*, 4> kFeet = {"lfoot", "ltoes", "rfoot", "rtoes"};

using Tips = std::vector<glm::dvec3>;  // world tips, one per bone of a pose

// The raw 10_01 recording and the measures the loop is held to.
struct KickRecording {
  motion::AsfSkeleton asf = motion::read_asf_file(shared_mocap("cmu_10/10.asf"));
  motion::Skeleton skeleton{asf};
  motion::RawClip raw{skeleton, motion::read_amc_file(shared_mocap("cmu_10/10_01.amc"), asf), kFps};
  std::vector<std::uint16_t> feet;  // bone indices of kFeet

  KickRecording() {
    for (const char* name : kFeet) {
      const int bone = skeleton.find_bone(name);
      EXPECT_GE(bone, 0) << name;
      feet.push_back(static_cast<std::uint16_t>(std::max(bone, 0)));
    }
  }

  Tips tips_at(double time) const {
    std::vector<motion::LocalPose> local(skeleton.bone_count());
    std::vector<motion::WorldPose> world(skeleton.bone_count());
    EXPECT_TRUE((motion::RawSampleJob{&raw, time, local}.Run()));
    EXPECT_TRUE((motion::LocalToWorldJob{&skeleton, local, world}.Run()));
    Tips tips(world.size());
    for (std::size_t b = 0; b < world.size(); ++b) tips[b] = world[b].tip;
    return tips;
  }
  // The recording's frames, sampled every `step` seconds from frame 0.
  std::vector<Tips> sampled(double step) const {
    std::vector<Tips> out;
    for (double t = 0.0; t <= raw.duration() + 1e-9; t += step) out.push_back(tips_at(t));
    return out;
  }
  // The largest move of any bone tip between two poses `step` seconds apart in the recording,
  // over every start frame.
  double largest_move(double step) const {
    double largest = 0.0;
    for (std::size_t f = 0; static_cast<double>(f) / kFps + step <= raw.duration() + 1e-9; ++f) {
      const double t = static_cast<double>(f) / kFps;
      const Tips a = tips_at(t);
      const Tips b = tips_at(t + step);
      for (std::size_t k = 0; k < a.size(); ++k)
        largest = std::max(largest, glm::length(b[k] - a[k]));
    }
    return largest;
  }
};

// Per pose: the fastest foot tip (central differences, `fps` samples per second) and the
// highest one; poses [first, last) need their neighbours in `poses`.
struct FeetFigures {
  double peak_speed = 0.0;
  double peak_height = 0.0;
};

FeetFigures feet_figures(const std::vector<Tips>& poses, const std::vector<std::uint16_t>& feet,
                         std::size_t first, std::size_t last, double fps) {
  FeetFigures out;
  for (std::size_t i = std::max<std::size_t>(first, 1); i < last && i + 1 < poses.size(); ++i)
    for (const std::uint16_t bone : feet) {
      out.peak_speed = std::max(out.peak_speed,
                                glm::length(poses[i + 1][bone] - poses[i - 1][bone]) * 0.5 * fps);
      out.peak_height = std::max(out.peak_height, poses[i][bone].y);
    }
  return out;
}

double largest_step(const std::vector<Tips>& poses) {
  double largest = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    for (std::size_t b = 0; b < poses[i].size(); ++b)
      largest = std::max(largest, glm::length(poses[i][b] - poses[i - 1][b]));
  return largest;
}

std::vector<Tips> tips_of(const std::vector<double>& values, std::size_t bones) {
  std::vector<Tips> out(values.size() / (3 * bones), Tips(bones));
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t b = 0; b < bones; ++b) {
      const double* v = &values[(i * bones + b) * 3];
      out[i][b] = {v[0], v[1], v[2]};
    }
  return out;
}

// What mocapd logs on stderr (at --log-level warn, the harness's) while it loads its clips and
// binds: the test's own stderr is pointed at a file while the daemon starts (the child
// inherits it), and the file is read once the daemon has exited.
std::string startup_log(std::vector<std::string> args) {
  const std::filesystem::path dir = make_temp_dir();
  const std::string path = (dir / "stderr.log").string();
  const int log = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  EXPECT_GE(log, 0) << path;
  const int saved = ::dup(2);
  ::dup2(log, 2);
  ::close(log);
  try {
    DaemonProcess daemon(std::move(args));
  } catch (...) {
    ::dup2(saved, 2);
    ::close(saved);
    throw;
  }
  ::dup2(saved, 2);
  ::close(saved);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove_all(dir);
  return text;
}

// The embedded demo is a run (loop = "auto"): its action fills the clip and a recorded window
// closes, which is no problem, so mocapd starts without a warning (the note is logged at
// info). Needs no shared data.
TEST(DaemonLoopNotes, TheDemoRunStartsWithoutAWarning) {
  const std::string log = startup_log({"--listen", "127.0.0.1:0"});
  EXPECT_EQ(log.find("[warning]"), std::string::npos) << log;
  EXPECT_EQ(log.find("the whole clip"), std::string::npos) << log;
}

class LoopShared : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAP_REQUIRE_SHARED_DATA();
    dir_ = make_temp_dir();
    std::ofstream(dir_ / "mocapd.toml")
        << "[[clip]]\nname = \"" << kClip << "\"\nskeleton = \""
        << shared_mocap("cmu_10/10.asf").string() << "\"\nmotion = \""
        << shared_mocap("cmu_10/10_01.amc").string() << "\"\nloop = \"auto\"\n";
    const auto started = std::chrono::steady_clock::now();
    daemon_ = std::make_unique<DaemonProcess>(
        std::vector<std::string>{"--listen", "127.0.0.1:0", "--config", config()});
    std::printf("mocapd startup (10_01 parse + fit + loop with a transition): %.3f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    client_ = std::make_unique<Client>(daemon_->endpoints().at(0));
    client_->handshake();
    client_->send(1, protocol::ListClips{});
    const auto reply = client_->expect_reply(1);
    ASSERT_TRUE(std::holds_alternative<protocol::Clips>(reply.body));
    const auto& clips = std::get<protocol::Clips>(reply.body).clips;
    ASSERT_EQ(clips.size(), 1u);
    info_ = clips.front();
    ASSERT_TRUE(info_.loop.has_loop) << "10_01 under loop = \"auto\" has no loop";
  }
  void TearDown() override {
    client_.reset();
    daemon_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  std::string config() const { return (dir_ / "mocapd.toml").string(); }

  // World tips of every bone in loop mode at `times`, queried in batches.
  std::vector<Tips> loop_tips(const std::vector<double>& times, std::size_t bones) {
    std::vector<double> values;
    constexpr std::size_t kBatch = 256;
    for (std::size_t first = 0; first < times.size(); first += kBatch) {
      protocol::Query query;
      query.clip = kClip;
      query.mode = protocol::QueryMode::loop;
      query.kind = protocol::PoseKind::world_tips;
      query.times.assign(
          times.begin() + static_cast<std::ptrdiff_t>(first),
          times.begin() + static_cast<std::ptrdiff_t>(std::min(times.size(), first + kBatch)));
      client_->send(next_id_, query);
      const auto reply = client_->expect_reply(next_id_++);
      EXPECT_TRUE(std::holds_alternative<protocol::Poses>(reply.body))
          << "type " << static_cast<int>(protocol::message_type(reply.body));
      if (!std::holds_alternative<protocol::Poses>(reply.body)) return {};
      const auto& poses = std::get<protocol::Poses>(reply.body);
      values.insert(values.end(), poses.values.begin(), poses.values.end());
    }
    EXPECT_EQ(values.size(), times.size() * bones * 3);
    return tips_of(values, bones);
  }

  std::filesystem::path dir_;
  std::unique_ptr<DaemonProcess> daemon_;
  std::unique_ptr<Client> client_;
  protocol::ClipInfo info_;
  std::uint32_t next_id_ = 2;
};

// A real problem is still a warning: no recorded window around 10_01's kick closes, and
// mocapd says that its loop closes through a synthesised transition.
TEST(LoopSharedStartup, TheKickWarnsOfItsSynthesisedTransition) {
  MOCAP_REQUIRE_SHARED_DATA();
  const std::string log =
      startup_log({"--listen", "127.0.0.1:0", "--clip",
                   std::string(kClip) + "=" + shared_mocap("cmu_10/10.asf").string() + ":" +
                       shared_mocap("cmu_10/10_01.amc").string()});
  EXPECT_NE(log.find("[warning] clip \"kick\": loop: no recorded window holding the action"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("synthesised transition"), std::string::npos) << log;
}

TEST_F(LoopShared, KickLoopShowsTheKickEveryCycleWithoutJumps) {
  const KickRecording kick;
  const std::size_t bones = kick.skeleton.bone_count();
  const double period = info_.loop.period_s;
  const auto cycle_frames = static_cast<std::size_t>(std::llround(period * kFps));
  ASSERT_NEAR(static_cast<double>(cycle_frames) / kFps, period, 1e-9);
  std::printf("10_01 loop: frames %u..%u, transition %.3f s, period %.3f s\n",
              info_.loop.first_frame, info_.loop.last_frame, info_.loop.transition_s, period);

  // Three cycles at the recording's rate, with one sample either side for the speeds.
  constexpr std::size_t kCycles = 3;
  std::vector<double> times;
  for (std::size_t i = 0; i <= kCycles * cycle_frames + 1; ++i)
    times.push_back((static_cast<double>(i) - 1.0) / kFps);
  const std::vector<Tips> loop = loop_tips(times, bones);
  ASSERT_EQ(loop.size(), times.size());

  const std::vector<Tips> recording = kick.sampled(1.0 / kFps);
  const FeetFigures recorded = feet_figures(recording, kick.feet, 0, recording.size(), kFps);
  for (std::size_t cycle = 0; cycle < kCycles; ++cycle) {
    // loop[i] is at (i - 1) / fps: cycle c is poses 1 + c n .. 1 + (c + 1) n.
    const std::size_t first = 1 + cycle * cycle_frames;
    const FeetFigures played = feet_figures(loop, kick.feet, first, first + cycle_frames, kFps);
    std::printf("cycle %zu: peak foot speed %.1f / %.1f, height %.2f / %.2f units\n", cycle,
                played.peak_speed, recorded.peak_speed, played.peak_height, recorded.peak_height);
    EXPECT_GE(played.peak_speed, 0.9 * recorded.peak_speed) << "no kick in cycle " << cycle;
    EXPECT_GE(played.peak_height, 0.9 * recorded.peak_height) << "no kick in cycle " << cycle;
  }
  // Both seams and every transition included.
  const double recorded_step = largest_step(recording);
  const double played_step = largest_step(loop);
  std::printf("largest frame-to-frame move: loop %.3f, recording %.3f units\n", played_step,
              recorded_step);
  EXPECT_LE(played_step, 1.5 * recorded_step);
}

TEST_F(LoopShared, KickLoopStreamsContinuouslyAt37Hz) {
  const KickRecording kick;
  const std::size_t bones = kick.skeleton.bone_count();
  // Four clip seconds per wall second: three cycles (~9.7 s of clip) in under 3 s.
  constexpr double kRate = 37.0;
  constexpr double kSpeed = 4.0;
  const double step = kSpeed / kRate;
  const double cycles = 3.0;
  const auto wanted = static_cast<std::size_t>(std::ceil(cycles * info_.loop.period_s / step)) + 1;

  protocol::Subscribe request;
  request.clip = kClip;
  request.mode = protocol::QueryMode::loop;
  request.kind = protocol::PoseKind::world_tips;
  request.rate_hz = kRate;
  request.speed = kSpeed;
  request.start_time = 0.0;
  request.catch_up = true;  // a slot the loaded server misses comes late, not never
  client_->send(next_id_, request);
  const auto subscribed = client_->expect_reply(next_id_++);
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(subscribed.body));
  ASSERT_NEAR(std::get<protocol::Subscribed>(subscribed.body).rate_hz, kRate, 1e-9);

  std::vector<double> clip_times;
  std::vector<std::uint64_t> server_times;
  std::vector<double> values;
  std::uint64_t first_sequence = 0;
  while (clip_times.size() < wanted) {
    auto message = client_->receive(std::chrono::seconds(3));
    ASSERT_TRUE(message) << "the stream stopped after " << clip_times.size() << " poses";
    ASSERT_TRUE(std::holds_alternative<protocol::Pose>(message->body))
        << "type " << static_cast<int>(protocol::message_type(message->body));
    const auto& pose = std::get<protocol::Pose>(message->body);
    if (clip_times.empty()) first_sequence = pose.sequence;
    ASSERT_EQ(pose.sequence, first_sequence + clip_times.size()) << "a pose is missing";
    ASSERT_EQ(pose.values.size(), bones * 3);
    clip_times.push_back(pose.clip_time);
    server_times.push_back(pose.server_time_ns);
    values.insert(values.end(), pose.values.begin(), pose.values.end());
  }
  // Clip time runs at `speed` on the server's clock, forwards through the seams; the slots
  // are one period apart (the first interval anywhere up to one, SPEC 5.10), give or take how
  // late a loaded host samples one (catch-up slots carry the time they were due).
  for (std::size_t i = 1; i < clip_times.size(); ++i) {
    ASSERT_NEAR(clip_times[i] - clip_times[0],
                kSpeed * static_cast<double>(server_times[i] - server_times[0]) * 1e-9, 1e-6)
        << "pose " << i;
    ASSERT_GT(clip_times[i] - clip_times[i - 1], 0.0) << "pose " << i;
    ASSERT_LT(clip_times[i] - clip_times[i - 1], 2.0 * step) << "pose " << i;
  }
  EXPECT_GT(clip_times.back() - clip_times.front(), 2.9 * info_.loop.period_s);

  // The stream is the loop QUERY answers at the same clip times...
  const std::vector<Tips> streamed = tips_of(values, bones);
  const std::vector<Tips> queried = loop_tips(clip_times, bones);
  ASSERT_EQ(queried.size(), streamed.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < streamed.size(); ++i)
    for (std::size_t b = 0; b < bones; ++b)
      worst = std::max(worst, glm::length(streamed[i][b] - queried[i][b]));
  EXPECT_LT(worst, 1e-6) << "stream vs QUERY, units";
  // ...and moves between poses no more than the recording does at the same sampling (a pose
  // sampled late is that much further on: the allowance grows with its interval).
  const double recorded_step = kick.largest_move(step);
  double worst_ratio = 0.0;
  for (std::size_t i = 1; i < streamed.size(); ++i) {
    double move = 0.0;
    for (std::size_t b = 0; b < bones; ++b)
      move = std::max(move, glm::length(streamed[i][b] - streamed[i - 1][b]));
    const double interval = std::max(step, clip_times[i] - clip_times[i - 1]);
    worst_ratio = std::max(worst_ratio, move / (recorded_step * interval / step));
  }
  std::printf("37 Hz x%.0f: %zu poses, largest move / the recording's %.3f units = %.3f\n", kSpeed,
              streamed.size(), recorded_step, worst_ratio);
  EXPECT_LE(worst_ratio, 1.5);
}

}  // namespace
}  // namespace mocap::test
