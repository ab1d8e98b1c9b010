#pragma once
// Bone-name lookup on string_views (no std::string per AMC line): an open-addressing hash
// table of bone indices keyed by FNV-1a of the name.

#include <cstdint>
#include <string_view>
#include <vector>

namespace mocap::motion::detail {

class BoneNameIndex {
 public:
  // `expected_count` sizes the table; more inserts still work (it grows).
  explicit BoneNameIndex(std::size_t expected_count = 32);

  // Adds `name` -> `index`; returns the index already stored if the name is taken.
  int insert(std::string_view name, int index);
  // The index stored for `name`, or -1.
  int find(std::string_view name) const noexcept;

 private:
  struct Slot {
    std::string_view name;  // views into caller-owned names (skeleton or parsed text)
    int index = -1;
  };

  static std::uint32_t hash(std::string_view name) noexcept {
    std::uint32_t h = 2166136261u;
    for (const char c : name) h = (h ^ static_cast<unsigned char>(c)) * 16777619u;
    return h;
  }
  void grow();

  std::vector<Slot> slots_;
  std::size_t used_ = 0;
};

}  // namespace mocap::motion::detail
