// mocap-test-fastdds-sub: a ROS 2 subscriber as the wire sees it, built on eProsima Fast DDS
// (not the DDS implementation mocapd publishes with). It joins a DDS domain with default
// participant QoS (default multicast discovery), reads rt/joint_states and rt/tf with the QoS a
// ROS 2 node uses, and prints every sample as one JSON line. tests/dds/test_ros2_interop.py runs
// it against mocapd's [[dds]] output.
//
//   mocap-test-fastdds-sub --domain N --topics joint_states,tf [--namespace NS] --samples K
//                          --timeout S [--output samples|timing] [--multicast GROUP:PORT]
//
// --namespace NS reads rt/NS/joint_states (the topic joint_states of a node in namespace /NS);
// TF is rt/tf in every namespace, as tf2 has it.
// --multicast GROUP:PORT makes that the participant's default multicast locator, so that a writer
// can send one datagram to every reader listening there instead of one per reader
// (tests/bench/dds_fanout.py).
//
// stdout, one JSON object per line:
//   {"event": "matched", "topic": T, "matched_publishers": N}       on every match change
//   {"topic": "rt/joint_states", "stamp": {"sec", "nanosec"}, "frame_id", "names",
//    "positions", "velocities", "efforts"}                          the first K samples of T
//   {"topic": "rt/tf", "transforms": [{"stamp", "frame_id", "child_frame_id",
//    "translation": [x, y, z], "rotation": [x, y, z, w]}]}
//   {"event": "done", "topics": {T: {"samples", "matched_publishers", "rejected_samples",
//    "lost_samples"}}}                                               last, on success and timeout
// With --output timing no sample line is printed; instead each topic of the "done" line also
// carries "stamps_ns" (header stamp) and "received_ns" (CLOCK_REALTIME when the sample was
// taken) of its first K samples, for latency and loss figures without the cost of printing.
// Exit status: 0 once every topic has K samples; 1 on timeout (the reason on stderr); 2 on bad
// arguments or a DDS entity that cannot be created.

#include "ros_message_types.hpp"

#include <mocap/jsontext/json_text.hpp>

#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include <unistd.h>
#include <iostream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace {

namespace dds = eprosima::fastdds::dds;
using mocap::dds_test::JointStateMessage;
using mocap::dds_test::TfMessage;
using mocap::jsontext::format_double;
using mocap::jsontext::json_quote;

constexpr const char* kProgram = "mocap-test-fastdds-sub";

struct Options {
  int domain = -1;
  bool joint_states = false;
  bool tf = false;
  std::string ros_namespace;  // without leading or trailing '/'
  long samples = 0;
  double timeout_s = 0;
  bool timing_only = false;     // --output timing
  std::string multicast_group;  // --multicast: empty, or an IPv4 group and a port
  std::uint32_t multicast_port = 0;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << kProgram << ": " << message << "\n"
            << "usage: " << kProgram
            << " --domain N --topics joint_states,tf [--namespace NS] --samples K"
               " --timeout S [--output samples|timing] [--multicast GROUP:PORT]\n";
  std::exit(2);
}

long parse_integer(const std::string& text, const char* flag, long min, long max) {
  std::size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || value < min || value > max)
    usage_error(std::string(flag) + ": expected an integer in " + std::to_string(min) + ".." +
                std::to_string(max) + ", got '" + text + "'");
  return value;
}

double parse_seconds(const std::string& text, const char* flag) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !(value > 0) || value > 86400)
    usage_error(std::string(flag) + ": expected seconds in (0, 86400], got '" + text + "'");
  return value;
}

void parse_topics(const std::string& list, Options& options) {
  std::size_t start = 0;
  while (start <= list.size()) {
    std::size_t comma = list.find(',', start);
    if (comma == std::string::npos) comma = list.size();
    const std::string topic = list.substr(start, comma - start);
    if (topic == "joint_states")
      options.joint_states = true;
    else if (topic == "tf")
      options.tf = true;
    else
      usage_error("--topics: unknown topic '" + topic + "' (joint_states, tf)");
    start = comma + 1;
  }
}

Options parse_options(int argc, char** argv) {
  Options options;
  bool have_topics = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage_error(flag + ": missing value");
    const std::string value = argv[++i];
    if (flag == "--domain") {
      // DDS's port mapping (PB 7400 + DG 250 per domain) leaves 0..232 for UDP ports.
      options.domain = static_cast<int>(parse_integer(value, "--domain", 0, 232));
    } else if (flag == "--topics") {
      parse_topics(value, options);
      have_topics = true;
    } else if (flag == "--namespace") {
      std::string_view text = value;
      while (!text.empty() && text.front() == '/') text.remove_prefix(1);
      while (!text.empty() && text.back() == '/') text.remove_suffix(1);
      options.ros_namespace = text;
    } else if (flag == "--samples") {
      options.samples = parse_integer(value, "--samples", 1, 10'000'000);
    } else if (flag == "--timeout") {
      options.timeout_s = parse_seconds(value, "--timeout");
    } else if (flag == "--output") {
      if (value != "samples" && value != "timing")
        usage_error("--output: expected samples or timing, got '" + value + "'");
      options.timing_only = value == "timing";
    } else if (flag == "--multicast") {
      const std::size_t colon = value.rfind(':');
      if (colon == std::string::npos ||
          !eprosima::fastrtps::rtps::IPLocator::isIPv4(value.substr(0, colon)))
        usage_error("--multicast: expected IPV4_GROUP:PORT, got '" + value + "'");
      options.multicast_group = value.substr(0, colon);
      options.multicast_port = static_cast<std::uint32_t>(
          parse_integer(value.substr(colon + 1), "--multicast", 1, 65535));
    } else {
      usage_error("unknown option '" + flag + "'");
    }
  }
  if (options.domain < 0) usage_error("--domain is required");
  if (!have_topics) usage_error("--topics is required");
  if (options.samples == 0) usage_error("--samples is required");
  if (options.timeout_s == 0) usage_error("--timeout is required");
  return options;
}

// ROS 2 maps topic /NS/NAME to the DDS topic rt/NS/NAME. A node in namespace NS reads its
// relative topic joint_states there, but tf2 listens on the absolute /tf, whatever the namespace.
std::string joint_states_topic(const Options& options) {
  if (options.ros_namespace.empty()) return "rt/joint_states";
  return "rt/" + options.ros_namespace + "/joint_states";
}
constexpr const char* kTfTopic = "rt/tf";

// Everything the reader threads report, guarded by one mutex so that JSON lines never interleave
// and the main thread can wait for "K samples on every topic".
class Progress {
 public:
  void print_line(const std::string& line) {
    std::lock_guard lock(mutex_);
    std::cout << line << '\n' << std::flush;
  }
  // Prints `line` if the topic still wants samples; true when it did.
  bool add_sample(long& count, long wanted, const std::string& line) {
    std::lock_guard lock(mutex_);
    if (count >= wanted) return false;
    ++count;
    std::cout << line << '\n' << std::flush;
    changed_.notify_all();
    return true;
  }
  template <typename Predicate>
  bool wait_until(std::chrono::steady_clock::time_point deadline, Predicate done) {
    std::unique_lock lock(mutex_);
    return changed_.wait_until(lock, deadline, done);
  }
  std::mutex& mutex() { return mutex_; }
  // The caller holds mutex().
  void notify() { changed_.notify_all(); }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
};

std::string json_stamp(const mocap::dds_test::RosTime& stamp) {
  return "{\"sec\": " + std::to_string(stamp.sec) +
         ", \"nanosec\": " + std::to_string(stamp.nanosec) + "}";
}

std::int64_t ros_time_ns(const mocap::dds_test::RosTime& stamp) {
  return std::int64_t{stamp.sec} * 1'000'000'000 + stamp.nanosec;
}

std::string json_integers(const std::vector<std::int64_t>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i)
    text += (i ? ", " : "") + std::to_string(values[i]);
  return text + "]";
}

std::string json_doubles(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i)
    text += (i ? ", " : "") + format_double(values[i]);
  return text + "]";
}

std::string json_strings(const std::vector<std::string>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + json_quote(values[i]);
  return text + "]";
}

std::string json_sample(const std::string& topic, const JointStateMessage& message) {
  return "{\"topic\": " + json_quote(topic) + ", \"stamp\": " + json_stamp(message.header.stamp) +
         ", \"frame_id\": " + json_quote(message.header.frame_id) +
         ", \"names\": " + json_strings(message.name) +
         ", \"positions\": " + json_doubles(message.position) +
         ", \"velocities\": " + json_doubles(message.velocity) +
         ", \"efforts\": " + json_doubles(message.effort) + "}";
}

std::string json_sample(const std::string& topic, const TfMessage& message) {
  std::string text = "{\"topic\": " + json_quote(topic) + ", \"transforms\": [";
  for (std::size_t i = 0; i < message.transforms.size(); ++i) {
    const auto& transform = message.transforms[i];
    const auto& t = transform.translation;
    const auto& q = transform.rotation;
    text += (i ? ", " : "");
    text += "{\"stamp\": " + json_stamp(transform.header.stamp) +
            ", \"frame_id\": " + json_quote(transform.header.frame_id) +
            ", \"child_frame_id\": " + json_quote(transform.child_frame_id) +
            ", \"translation\": " + json_doubles({t.x, t.y, t.z}) +
            ", \"rotation\": " + json_doubles({q.x, q.y, q.z, q.w}) + "}";
  }
  return text + "]}";
}

// One topic's reader: takes every sample as it arrives, prints the first `wanted`.
template <typename Message, typename MessageType>
class TopicReader final : public dds::DataReaderListener {
 public:
  TopicReader(std::string topic_name, const char* type_name, int history_depth,
              const Options& options, Progress& progress)
      : topic_name_(std::move(topic_name)),
        type_(new MessageType(type_name)),
        type_support_(type_),
        history_depth_(history_depth),
        wanted_(options.samples),
        options_(options),
        progress_(progress) {
    if (options.timing_only) {
      stamps_ns_.reserve(static_cast<std::size_t>(wanted_));
      received_ns_.reserve(static_cast<std::size_t>(wanted_));
    }
  }

  // Registers the type and creates topic and reader; false (with the reason on stderr) when
  // Fast DDS refuses one of them.
  bool open(dds::DomainParticipant& participant, dds::Subscriber& subscriber) {
    if (type_support_.register_type(&participant) != ReturnCode::RETCODE_OK)
      return fail("cannot register type " + std::string(type_support_.get_type_name()));
    topic_ = participant.create_topic(topic_name_, type_support_.get_type_name(),
                                      dds::TOPIC_QOS_DEFAULT);
    if (topic_ == nullptr) return fail("cannot create topic " + topic_name_);
    // ROS 2's default subscription QoS (rmw_qos_profile_default): reliable, volatile,
    // keep-last with the depth the ROS 2 tools use (10 for joint_states, 100 for tf).
    dds::DataReaderQos qos = dds::DATAREADER_QOS_DEFAULT;
    qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = history_depth_;
    // Payloads as large as they come, not m_typeSize bytes per history slot up front.
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    reader_ = subscriber.create_datareader(topic_, qos, this);
    if (reader_ == nullptr) return fail("cannot create a reader of " + topic_name_);
    return true;
  }

  void close(dds::DomainParticipant& participant, dds::Subscriber& subscriber) {
    if (reader_ != nullptr) subscriber.delete_datareader(reader_);
    if (topic_ != nullptr) participant.delete_topic(topic_);
    reader_ = nullptr;
    topic_ = nullptr;
  }

  void on_data_available(dds::DataReader* reader) override {
    Message message;
    dds::SampleInfo info;
    while (reader->take_next_sample(&message, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data) continue;  // a disposal or unregistration, no payload
      if (options_.timing_only)
        record_timing(message);
      else
        progress_.add_sample(samples_, wanted_, json_sample(topic_name_, message));
    }
  }

  void on_subscription_matched(dds::DataReader*,
                               const dds::SubscriptionMatchedStatus& status) override {
    {
      std::lock_guard lock(progress_.mutex());
      matched_publishers_ = status.current_count;
    }
    progress_.print_line("{\"event\": \"matched\", \"topic\": " + json_quote(topic_name_) +
                         ", \"matched_publishers\": " + std::to_string(status.current_count) + "}");
  }

  void on_requested_incompatible_qos(dds::DataReader*,
                                     const dds::RequestedIncompatibleQosStatus& status) override {
    std::lock_guard lock(progress_.mutex());
    std::cerr << kProgram << ": " << topic_name_
              << ": a publisher offers incompatible QoS (policy id " << status.last_policy_id
              << ", " << status.total_count << " so far)\n";
  }

  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& status) override {
    std::lock_guard lock(progress_.mutex());
    lost_samples_ = status.total_count;
  }

  // The caller holds progress.mutex().
  bool complete() const { return samples_ >= wanted_; }
  std::string status_text() const {
    std::string text = topic_name_ + ": " + std::to_string(samples_) + " of " +
                       std::to_string(wanted_) + " samples from " +
                       std::to_string(matched_publishers_) + " matched publisher(s)";
    if (type_->rejected_samples() > 0)
      text += ", " + std::to_string(type_->rejected_samples()) +
              " sample(s) not decodable: " + type_->first_rejection();
    if (lost_samples_ > 0) text += ", " + std::to_string(lost_samples_) + " lost";
    return text;
  }
  std::string status_json() const {
    std::string text = json_quote(topic_name_) + ": {\"samples\": " + std::to_string(samples_) +
                       ", \"matched_publishers\": " + std::to_string(matched_publishers_) +
                       ", \"rejected_samples\": " + std::to_string(type_->rejected_samples()) +
                       ", \"lost_samples\": " + std::to_string(lost_samples_);
    if (options_.timing_only)
      text += ", \"stamps_ns\": " + json_integers(stamps_ns_) +
              ", \"received_ns\": " + json_integers(received_ns_);
    return text + "}";
  }

 private:
  using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

  bool fail(const std::string& message) {
    std::cerr << kProgram << ": " << message << "\n";
    return false;
  }

  static std::int64_t stamp_ns(const JointStateMessage& message) {
    return ros_time_ns(message.header.stamp);
  }
  static std::int64_t stamp_ns(const TfMessage& message) {
    return message.transforms.empty() ? 0 : ros_time_ns(message.transforms.front().header.stamp);
  }

  // Taken first, so that the figure covers DDS's delivery and not the bookkeeping here.
  void record_timing(const Message& message) {
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    const std::int64_t received = std::int64_t{now.tv_sec} * 1'000'000'000 + now.tv_nsec;
    std::lock_guard lock(progress_.mutex());
    if (samples_ >= wanted_) return;
    stamps_ns_.push_back(stamp_ns(message));
    received_ns_.push_back(received);
    ++samples_;
    progress_.notify();
  }

  std::string topic_name_;
  MessageType* type_;  // owned by type_support_
  dds::TypeSupport type_support_;
  int history_depth_;
  long wanted_;
  const Options& options_;
  Progress& progress_;
  dds::Topic* topic_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  long samples_ = 0;  // guarded by progress_.mutex()
  int matched_publishers_ = 0;
  int lost_samples_ = 0;
  std::vector<std::int64_t> stamps_ns_;  // --output timing, guarded by progress_.mutex()
  std::vector<std::int64_t> received_ns_;
};

using JointStateReader = TopicReader<JointStateMessage, mocap::dds_test::JointStateType>;
using TfReader = TopicReader<TfMessage, mocap::dds_test::TfMessageType>;

// With --multicast the group is the participant's default multicast locator: every reader then
// listens there as well as on the participant's unicast port, and a writer may choose either
// (one reader: unicast; several: one datagram to the group).
dds::DomainParticipantQos participant_qos(const Options& options) {
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  if (!options.multicast_group.empty()) {
    eprosima::fastrtps::rtps::Locator_t locator;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, options.multicast_group);
    locator.port = options.multicast_port;
    qos.wire_protocol().default_multicast_locator_list.push_back(locator);
    // Set alone, the multicast list leaves the participant without a usable default unicast
    // locator for user data: a writer that picks unicast (one reader) would send into nothing.
    // So the unicast one is given as well, on every interface, at a port of this process's.
    eprosima::fastrtps::rtps::Locator_t unicast;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(unicast, "0.0.0.0");
    unicast.port = 20000 + static_cast<std::uint32_t>(getpid()) % 20000;
    qos.wire_protocol().default_unicast_locator_list.push_back(unicast);
  }
  return qos;
}

int run(const Options& options) {
  Progress progress;
  std::vector<std::unique_ptr<JointStateReader>> joint_state_readers;
  std::vector<std::unique_ptr<TfReader>> tf_readers;
  if (options.joint_states)
    joint_state_readers.push_back(std::make_unique<JointStateReader>(
        joint_states_topic(options), mocap::dds_test::kJointStateTypeName, 10, options, progress));
  if (options.tf)
    tf_readers.push_back(std::make_unique<TfReader>(kTfTopic, mocap::dds_test::kTfMessageTypeName,
                                                    100, options, progress));

  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipant* participant =
      factory->create_participant(options.domain, participant_qos(options));
  if (participant == nullptr) {
    std::cerr << kProgram << ": cannot join DDS domain " << options.domain << "\n";
    return 2;
  }
  dds::Subscriber* subscriber = participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  bool opened = subscriber != nullptr;
  for (auto& reader : joint_state_readers)
    opened = opened && reader->open(*participant, *subscriber);
  for (auto& reader : tf_readers) opened = opened && reader->open(*participant, *subscriber);

  bool complete = false;
  if (opened) {
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(options.timeout_s));
    complete = progress.wait_until(deadline, [&] {
      for (auto& reader : joint_state_readers)
        if (!reader->complete()) return false;
      for (auto& reader : tf_readers)
        if (!reader->complete()) return false;
      return true;
    });
  }

  // Readers first, so no listener runs while the summary is written.
  for (auto& reader : joint_state_readers) reader->close(*participant, *subscriber);
  for (auto& reader : tf_readers) reader->close(*participant, *subscriber);
  if (subscriber != nullptr) participant->delete_subscriber(subscriber);
  factory->delete_participant(participant);
  if (!opened) return 2;

  std::string summary = "{\"event\": \"done\", \"topics\": {";
  std::string reasons;
  bool first = true;
  auto describe = [&](const auto& reader) {
    summary += (first ? "" : ", ") + reader->status_json();
    reasons += "\n  " + reader->status_text();
    first = false;
  };
  for (auto& reader : joint_state_readers) describe(reader);
  for (auto& reader : tf_readers) describe(reader);
  progress.print_line(summary + "}}");
  if (!complete) {
    std::cerr << kProgram << ": timeout after " << options.timeout_s << " s in DDS domain "
              << options.domain << " before every topic had " << options.samples
              << " sample(s):" << reasons << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return run(parse_options(argc, argv)); }
