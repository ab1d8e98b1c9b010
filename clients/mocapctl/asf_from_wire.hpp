#pragma once
// A SKELETON message (SPEC.md 5.7) as the ASF data it describes: the inverse of mocapd's
// skeleton_message (server/daemon/clip_messages.cpp), field by field. Here rather than in either
// library because mocap::motion and mocap::protocol are leaves that never include each other.

#include "mocap/motion/acclaim.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::ctl {

// What SKELETON does not carry is left at its default: no :version or :documentation, mass 1;
// bone ids are the bone indices (the root's 0), as ASF files number them.
motion::AsfSkeleton asf_from_wire(const protocol::Skeleton& skeleton);

}  // namespace mocap::ctl
