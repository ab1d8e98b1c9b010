#include "bone_name_index.hpp"

namespace mocap::motion::detail {

namespace {
std::size_t table_size_for(std::size_t count) {
  std::size_t size = 16;
  while (size < count * 2) size *= 2;  // load factor <= 1/2 keeps probe chains short
  return size;
}
}  // namespace

BoneNameIndex::BoneNameIndex(std::size_t expected_count) : slots_(table_size_for(expected_count)) {}

int BoneNameIndex::insert(std::string_view name, int index) {
  if ((used_ + 1) * 2 > slots_.size()) grow();
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(name) & mask;; i = (i + 1) & mask) {
    Slot& slot = slots_[i];
    if (slot.index < 0) {
      slot = {name, index};
      ++used_;
      return index;
    }
    if (slot.name == name) return slot.index;
  }
}

int BoneNameIndex::find(std::string_view name) const noexcept {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(name) & mask;; i = (i + 1) & mask) {
    const Slot& slot = slots_[i];
    if (slot.index < 0) return -1;
    if (slot.name == name) return slot.index;
  }
}

void BoneNameIndex::grow() {
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(old.size() * 2, Slot{});
  used_ = 0;
  for (const Slot& slot : old) {
    if (slot.index >= 0) insert(slot.name, slot.index);
  }
}

}  // namespace mocap::motion::detail
