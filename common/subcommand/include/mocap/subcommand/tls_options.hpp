#pragma once
// The TLS flags of the programs that connect to mocapd (mocapctl, mocap-view): their names and
// help, and the refusal of those flags for a server that is not reached over TLS (they would
// otherwise be ignored without a word). Target mocap::subcommand_tls, apart from
// mocap::subcommand so that `mocap`, which never connects, does not link OpenSSL.

#include <string>

#include <CLI/CLI.hpp>

#include "mocap/net/tls_client.hpp"
#include "mocap/subcommand/subcommand.hpp"

namespace mocap::subcommand {

// Adds --ca, --cert, --key and --server-name to `app`, filling `tls`.
inline void add_tls_client_options(CLI::App& app, net::TlsClientOptions& tls) {
  app.add_option("--ca", tls.ca_file,
                 "TLS: PEM CA file the server's certificate must chain to (default: the "
                 "system's CAs)")
      ->type_name("FILE");
  app.add_option("--cert", tls.certificate_file,
                 "TLS: PEM client certificate, for a server that asks for one")
      ->type_name("FILE");
  app.add_option("--key", tls.private_key_file,
                 "TLS: PEM private key of --cert (default: in the --cert file)")
      ->type_name("FILE");
  app.add_option("--server-name", tls.server_name,
                 "TLS: the name the server's certificate must carry (default: the --server host)")
      ->type_name("NAME");
}

// The first of --ca, --cert, --key and --server-name that was given, or nullptr.
inline const char* first_tls_flag(const net::TlsClientOptions& tls) {
  return !tls.ca_file.empty()            ? "--ca"
         : !tls.certificate_file.empty() ? "--cert"
         : !tls.private_key_file.empty() ? "--key"
         : !tls.server_name.empty()      ? "--server-name"
                                         : nullptr;
}

// UsageError "FLAG is for TLS: REMEDY" when a TLS flag was given but `uses_tls` is false;
// `remedy` says how to ask for TLS ("use --server tls://HOST:PORT").
inline void refuse_tls_options_without_tls(const net::TlsClientOptions& tls, bool uses_tls,
                                           const std::string& remedy) {
  if (const char* flag = first_tls_flag(tls); flag != nullptr && !uses_tls)
    throw UsageError(std::string(flag) + " is for TLS: " + remedy);
}

}  // namespace mocap::subcommand
