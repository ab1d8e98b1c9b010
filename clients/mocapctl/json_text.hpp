#pragma once
// mocapctl's JSON spelling is the shared one (mocap::jsontext), so its output stays byte-identical
// with `mocap sample --json`.

#include "mocap/jsontext/json_text.hpp"

namespace mocap::ctl {

using jsontext::format_double;
using jsontext::json_quote;

}  // namespace mocap::ctl
