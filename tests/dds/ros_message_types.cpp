#include "ros_message_types.hpp"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace mocap::dds_test {
namespace {

using eprosima::fastcdr::Cdr;

// XCDR1 sizes: every primitive aligned to its own size (8 for double), counted from the first
// byte after the encapsulation header; a string is a u32 length (with the NUL), its bytes and NUL.
std::size_t aligned(std::size_t offset, std::size_t alignment) {
  return (offset + alignment - 1) / alignment * alignment;
}
std::size_t add_u32(std::size_t offset) { return aligned(offset, 4) + 4; }
std::size_t add_double(std::size_t offset) { return aligned(offset, 8) + 8; }
std::size_t add_string(std::size_t offset, const std::string& text) {
  return add_u32(offset) + text.size() + 1;
}
std::size_t add_header(std::size_t offset, const RosHeader& header) {
  return add_string(add_u32(add_u32(offset)), header.frame_id);
}
std::size_t add_doubles(std::size_t offset, const std::vector<double>& values) {
  offset = add_u32(offset);
  for (std::size_t i = 0; i < values.size(); ++i) offset = add_double(offset);
  return offset;
}

std::uint32_t with_encapsulation(std::size_t body_bytes) {
  return static_cast<std::uint32_t>(4 + body_bytes);
}

// Sequences are written element by element so that an empty one carries no element padding,
// exactly as the size functions above count it.
void serialize_header(Cdr& cdr, const RosHeader& header) {
  cdr.serialize(header.stamp.sec);
  cdr.serialize(header.stamp.nanosec);
  cdr.serialize(header.frame_id);
}
void serialize_doubles(Cdr& cdr, const std::vector<double>& values) {
  cdr.serialize(static_cast<std::uint32_t>(values.size()));
  for (double value : values) cdr.serialize(value);
}

std::uint32_t read_length(Cdr& cdr, std::uint32_t max_elements, const char* field) {
  std::uint32_t length = 0;
  cdr.deserialize(length);
  if (length > max_elements)
    throw std::runtime_error(std::string(field) + ": sequence length " + std::to_string(length) +
                             " exceeds the " + std::to_string(max_elements) + "-byte sample");
  return length;
}
void deserialize_header(Cdr& cdr, RosHeader& header) {
  cdr.deserialize(header.stamp.sec);
  cdr.deserialize(header.stamp.nanosec);
  cdr.deserialize(header.frame_id);
}
void deserialize_doubles(Cdr& cdr, std::vector<double>& values, std::uint32_t max_elements,
                         const char* field) {
  values.resize(read_length(cdr, max_elements, field));
  for (double& value : values) cdr.deserialize(value);
}

}  // namespace

void serialize(Cdr& cdr, const JointStateMessage& message) {
  serialize_header(cdr, message.header);
  cdr.serialize(static_cast<std::uint32_t>(message.name.size()));
  for (const std::string& name : message.name) cdr.serialize(name);
  serialize_doubles(cdr, message.position);
  serialize_doubles(cdr, message.velocity);
  serialize_doubles(cdr, message.effort);
}

void serialize(Cdr& cdr, const TfMessage& message) {
  cdr.serialize(static_cast<std::uint32_t>(message.transforms.size()));
  for (const TransformStampedMessage& transform : message.transforms) {
    serialize_header(cdr, transform.header);
    cdr.serialize(transform.child_frame_id);
    for (double value :
         {transform.translation.x, transform.translation.y, transform.translation.z,
          transform.rotation.x, transform.rotation.y, transform.rotation.z, transform.rotation.w})
      cdr.serialize(value);
  }
}

void deserialize(Cdr& cdr, JointStateMessage& message, std::uint32_t max_elements) {
  deserialize_header(cdr, message.header);
  message.name.resize(read_length(cdr, max_elements, "JointState.name"));
  for (std::string& name : message.name) cdr.deserialize(name);
  deserialize_doubles(cdr, message.position, max_elements, "JointState.position");
  deserialize_doubles(cdr, message.velocity, max_elements, "JointState.velocity");
  deserialize_doubles(cdr, message.effort, max_elements, "JointState.effort");
}

void deserialize(Cdr& cdr, TfMessage& message, std::uint32_t max_elements) {
  message.transforms.resize(read_length(cdr, max_elements, "TFMessage.transforms"));
  for (TransformStampedMessage& transform : message.transforms) {
    deserialize_header(cdr, transform.header);
    cdr.deserialize(transform.child_frame_id);
    for (double* value : {&transform.translation.x, &transform.translation.y,
                          &transform.translation.z, &transform.rotation.x, &transform.rotation.y,
                          &transform.rotation.z, &transform.rotation.w})
      cdr.deserialize(*value);
  }
}

std::uint32_t serialized_size(const JointStateMessage& message) {
  std::size_t offset = add_header(0, message.header);
  offset = add_u32(offset);
  for (const std::string& name : message.name) offset = add_string(offset, name);
  offset = add_doubles(offset, message.position);
  offset = add_doubles(offset, message.velocity);
  return with_encapsulation(add_doubles(offset, message.effort));
}

std::uint32_t serialized_size(const TfMessage& message) {
  std::size_t offset = add_u32(0);
  for (const TransformStampedMessage& transform : message.transforms) {
    offset = add_string(add_header(offset, transform.header), transform.child_frame_id);
    for (int i = 0; i < 7; ++i) offset = add_double(offset);
  }
  return with_encapsulation(offset);
}

template <typename Message>
RosMessageType<Message>::RosMessageType(const char* type_name) {
  setName(type_name);
  m_typeSize = kMaxSampleBytes;
  m_isGetKeyDefined = false;  // ROS 2 topics are key-less (NO_KEY endpoints)
  // No TypeObject / TypeInformation for a hand-registered type: Fast DDS would otherwise look
  // for a generated factory; ROS 2 peers match on topic and type name alone.
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

template <typename Message>
bool RosMessageType<Message>::serialize(void* data,
                                        eprosima::fastrtps::rtps::SerializedPayload_t* payload) {
  const auto& message = *static_cast<const Message*>(data);
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->max_size);
  Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  payload->encapsulation = cdr.endianness() == Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
  try {
    cdr.serialize_encapsulation();
    mocap::dds_test::serialize(cdr, message);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
  payload->length = static_cast<std::uint32_t>(cdr.getSerializedDataLength());
  return true;
}

template <typename Message>
bool RosMessageType<Message>::deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload,
                                          void* data) {
  auto& message = *static_cast<Message*>(data);
  // Only plain CDR (XCDR1, what ROS 2 sends for these types) is this layout; XCDR2 aligns
  // doubles to 4 and would decode as garbage, so any other representation is refused by name.
  if (payload->length < 4) {
    reject("sample of " + std::to_string(payload->length) + " bytes has no encapsulation header");
    return false;
  }
  const unsigned representation = payload->data[0] * 256u + payload->data[1];
  if (representation != CDR_BE && representation != CDR_LE) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%04x", representation);
    reject(std::string("encapsulation 0x") + hex +
           " is not plain CDR (CDR_LE 0x0001 / CDR_BE 0x0000)");
    return false;
  }
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
  // The endianness is whatever the encapsulation header of the sample says (read_encapsulation
  // switches to it and restarts alignment after the header).
  Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  try {
    cdr.read_encapsulation();
    payload->encapsulation = cdr.endianness() == Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
    mocap::dds_test::deserialize(cdr, message, payload->length);
  } catch (const eprosima::fastcdr::exception::Exception& error) {
    reject(std::string("CDR of ") + getName() + ": " + error.what());
    return false;
  } catch (const std::runtime_error& error) {
    reject(std::string("CDR of ") + getName() + ": " + error.what());
    return false;
  }
  return true;
}

template <typename Message>
void RosMessageType<Message>::reject(std::string reason) {
  std::lock_guard lock(rejection_mutex_);
  if (rejected_samples_.fetch_add(1) == 0) first_rejection_ = std::move(reason);
}

template <typename Message>
std::string RosMessageType<Message>::first_rejection() const {
  std::lock_guard lock(rejection_mutex_);
  return first_rejection_;
}

template <typename Message>
std::function<std::uint32_t()> RosMessageType<Message>::getSerializedSizeProvider(void* data) {
  return [data] { return serialized_size(*static_cast<const Message*>(data)); };
}

template <typename Message>
void* RosMessageType<Message>::createData() {
  return new Message();
}

template <typename Message>
void RosMessageType<Message>::deleteData(void* data) {
  delete static_cast<Message*>(data);
}

template <typename Message>
bool RosMessageType<Message>::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) {
  return false;
}

template class RosMessageType<JointStateMessage>;
template class RosMessageType<TfMessage>;

}  // namespace mocap::dds_test
