#pragma once
// The ROS 2 messages mocapd publishes (sensor_msgs/JointState on rt/joint_states,
// tf2_msgs/TFMessage on rt/tf), laid out as rosidl_generator_dds_idl turns the .msg files into
// IDL, and registered with Fast DDS by hand: no fastddsgen, no ROS 2 installation. A reader of
// these types on another DDS implementation is what a ROS 2 node is on the wire.

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace eprosima::fastcdr {
class Cdr;
}

namespace mocap::dds_test {

// builtin_interfaces::msg::dds_::Time_
struct RosTime {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};

// std_msgs::msg::dds_::Header_
struct RosHeader {
  RosTime stamp;
  std::string frame_id;
};

// sensor_msgs::msg::dds_::JointState_
struct JointStateMessage {
  RosHeader header;
  std::vector<std::string> name;
  std::vector<double> position;
  std::vector<double> velocity;
  std::vector<double> effort;
};

// geometry_msgs::msg::dds_::Vector3_
struct RosVector3 {
  double x = 0, y = 0, z = 0;
};

// geometry_msgs::msg::dds_::Quaternion_ (ROS's default is the identity, w = 1)
struct RosQuaternion {
  double x = 0, y = 0, z = 0, w = 1;
};

// geometry_msgs::msg::dds_::TransformStamped_ with its Transform_ {translation, rotation}
struct TransformStampedMessage {
  RosHeader header;
  std::string child_frame_id;
  RosVector3 translation;
  RosQuaternion rotation;
};

// tf2_msgs::msg::dds_::TFMessage_
struct TfMessage {
  std::vector<TransformStampedMessage> transforms;
};

inline constexpr const char* kJointStateTypeName = "sensor_msgs::msg::dds_::JointState_";
inline constexpr const char* kTfMessageTypeName = "tf2_msgs::msg::dds_::TFMessage_";

// CDR (XCDR1, the encoding ROS 2 uses for these final structs) of each message, alignment counted
// from the end of the 4-byte encapsulation header. `serialized_size` is exact, header included.
void serialize(eprosima::fastcdr::Cdr& cdr, const JointStateMessage& message);
void serialize(eprosima::fastcdr::Cdr& cdr, const TfMessage& message);
// `max_elements` bounds every sequence length read (a length the payload cannot hold is refused
// before anything is allocated for it).
void deserialize(eprosima::fastcdr::Cdr& cdr, JointStateMessage& message,
                 std::uint32_t max_elements);
void deserialize(eprosima::fastcdr::Cdr& cdr, TfMessage& message, std::uint32_t max_elements);
std::uint32_t serialized_size(const JointStateMessage& message);
std::uint32_t serialized_size(const TfMessage& message);

// A key-less ROS 2 message type for Fast DDS 2.9. A sample may be up to `kMaxSampleBytes` (a
// JointState of a few hundred dofs is a few KiB); the readers use dynamic payload memory, so the
// bound costs nothing until a sample needs it.
template <typename Message>
class RosMessageType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  static constexpr std::uint32_t kMaxSampleBytes = 1u << 20;

  explicit RosMessageType(const char* type_name);

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override;

  // Samples Fast DDS received but this type could not decode (Fast DDS drops them silently),
  // and why the first one failed, so a test can tell a decoding failure from a lost sample.
  std::uint64_t rejected_samples() const { return rejected_samples_.load(); }
  std::string first_rejection() const;

 private:
  void reject(std::string reason);

  std::atomic<std::uint64_t> rejected_samples_{0};
  mutable std::mutex rejection_mutex_;
  std::string first_rejection_;
};

using JointStateType = RosMessageType<JointStateMessage>;
using TfMessageType = RosMessageType<TfMessage>;

}  // namespace mocap::dds_test
