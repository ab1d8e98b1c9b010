#pragma once
// PoseSource over mocap::client: QUERY requests for world transforms and tips. A broken
// connection is dropped and re-opened by the next call, so the viewer survives a server
// restart (the failing call still throws so the caller can show the error).

#include <memory>
#include <optional>

#include "mocap/client/client.hpp"
#include "mocap/client/endpoint.hpp"
#include "pose_source.hpp"

namespace mocap::viewer {

class ClientPoseSource final : public PoseSource {
 public:
  // `tls` says how to check a tls:// server (and which client certificate to show it).
  explicit ClientPoseSource(client::Endpoint endpoint, net::TlsClientOptions tls = {});

  std::vector<ClipSummary> clips() override;
  SkeletonInfo skeleton(const std::string& clip) override;
  std::vector<PoseFrame> poses(const std::string& clip, SampleMode mode,
                               std::span<const double> times) override;
  std::vector<RootSample> roots(const std::string& clip, SampleMode mode,
                                std::span<const double> times) override;
  std::string describe() const override;
  bool connected() const { return client_ != nullptr; }

 private:
  client::Client& connection();
  // Runs `call` on the connection; a transport failure drops it before rethrowing.
  template <typename Call>
  auto with_connection(Call&& call);

  client::Endpoint endpoint_;
  net::TlsClientOptions tls_;
  std::unique_ptr<client::Client> client_;
};

}  // namespace mocap::viewer
