#pragma once
// The conformance suite: named cases run against any server of protocol/SPEC.md. A case throws
// CaseFailure (what went wrong, with the SPEC section) or CaseSkipped (the server offers nothing
// the case could check, e.g. no clip with a loop); returning normally is a pass.

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "connection.hpp"
#include "mocap/client/endpoint.hpp"
#include "mocap/protocol/messages.hpp"
#include "roles.hpp"

namespace mocap::conformance {

class CaseFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CaseSkipped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline void require(bool condition, const std::string& message) {
  if (!condition) throw CaseFailure(message);
}

struct Options {
  client::Endpoint endpoint;
  Millis timeout{5000};
  std::optional<std::string> token;  // the server's auth token, for the RELOAD case
  bool allow_motion = false;         // cases may arm and play the server's rig (rig_deadman)
  net::TlsClientOptions tls;         // for a tls:// endpoint: --ca, --cert, --key, --server-name
  // --role-token ROLE=TOKEN: a token of each role (observer, operator, rig) for the roles_token_*
  // cases; --session-role: the role the server gives this suite's sessions (cases_roles.cpp).
  std::map<Role, std::string> role_tokens;
  std::optional<Role> session_role;
};

// What every case may ask about the server; answers are fetched once and shared.
class Context {
 public:
  explicit Context(Options options) : options_(std::move(options)) {}

  const Options& options() const noexcept { return options_; }
  Connection connect(int receive_buffer = 0) const;
  // Connected and past HELLO/WELCOME.
  Connection session() const;

  const protocol::Welcome& welcome();
  bool has_capability(std::string_view name);
  const std::vector<protocol::ClipInfo>& clips();
  // The first listed clip (CaseSkipped when the server lists none).
  const protocol::ClipInfo& any_clip();
  // A clip with has_loop, if any.
  std::optional<protocol::ClipInfo> loop_clip();
  const protocol::Skeleton& skeleton(const std::string& clip);
  // A clip name the server certainly does not have.
  std::string missing_clip_name();

 private:
  Options options_;
  std::mutex mutex_;
  std::optional<protocol::Welcome> welcome_;
  std::optional<std::vector<protocol::ClipInfo>> clips_;
  std::map<std::string, protocol::Skeleton> skeletons_;
};

struct Case {
  std::string name;
  std::string summary;
  std::function<void(Context&)> run;
};

// Grouped by the part of SPEC.md they exercise (one file each).
std::vector<Case> framing_cases();
std::vector<Case> request_error_cases();
std::vector<Case> query_cases();
std::vector<Case> stream_cases();
std::vector<Case> rig_cases();
std::vector<Case> hardening_cases();
std::vector<Case> loop_time_cases();
std::vector<Case> pose_consistency_cases();
std::vector<Case> role_cases();
std::vector<Case> all_cases();

// ---------------------------------------------------------------- helpers shared by cases

// CaseSkipped unless WELCOME lists capability `name`.
void require_capability(Context& context, std::string_view name);

std::string describe(const protocol::Message& message);
// `message` must be an ERROR for `request_id` with `code` and, when given, `failed_type`;
// its text must contain `text_contains`. Returns the ERROR.
protocol::Error require_error(const protocol::Message& message, std::uint32_t request_id,
                              protocol::ErrorCode code, std::optional<std::uint16_t> failed_type,
                              std::string_view text_contains, const std::string& what);
template <typename T>
const T& require_body(const protocol::Message& message, const std::string& what) {
  if (const T* body = std::get_if<T>(&message.body)) return *body;
  throw CaseFailure(what + ": got " + describe(message));
}
// GET_SKELETON, and QUERY / SUBSCRIBE when offered, naming `clip` (raw world_tips, all bones);
// the clip name comes first in each payload.
std::vector<protocol::Body> requests_naming(Context& context, const std::string& clip);
// A TIME round trip on `connection` answers: the session survived whatever came before.
void require_alive(Connection& connection, const std::string& after);
std::uint16_t code_of(protocol::MessageType type);

}  // namespace mocap::conformance
