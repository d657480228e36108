// Message authentication of an LCM team (--team-key): every datagram a keyed endpoint publishes
// ends with a 32-byte HMAC-SHA256 tag over the channel name and the encoded message (which holds
// the sender, its boot, its sequence and the payload), computed with the team's shared key by
// OpenSSL's libcrypto. A keyed receiver drops every datagram whose tag is missing or wrong before
// anything else looks at it. Threat model and limits: docs/SECURITY.md. Private to the LCM
// transport.
#ifndef ASAPP_SRC_TRANSPORT_LCM_LCM_AUTH_H_
#define ASAPP_SRC_TRANSPORT_LCM_LCM_AUTH_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace asapp::lcm_auth {

/// Bytes of the tag appended to an authenticated datagram.
constexpr std::size_t kTagBytes = 32;

/// Appends the tag of (channel, bytes) under `key` to `bytes`.
void Seal(const std::vector<std::uint8_t>& key, const std::string& channel, std::vector<std::uint8_t>* bytes);

/// True when the last kTagBytes of data[0, size) are the tag of (channel, the bytes before them)
/// under `key` (compared in constant time); *payload_size is then size - kTagBytes.
bool Open(const std::vector<std::uint8_t>& key, const std::string& channel, const std::uint8_t* data, std::size_t size,
          std::size_t* payload_size);

}  // namespace asapp::lcm_auth

#endif  // ASAPP_SRC_TRANSPORT_LCM_LCM_AUTH_H_
