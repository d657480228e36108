#include "lcm_auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <array>

namespace asapp::lcm_auth {
namespace {

/// HMAC-SHA256 over channel, a zero byte (the channel's end), then the message bytes.
std::array<std::uint8_t, kTagBytes> Tag(const std::vector<std::uint8_t>& key, const std::string& channel,
                                        const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> input;
  input.reserve(channel.size() + 1 + size);
  input.insert(input.end(), channel.begin(), channel.end());
  input.push_back(0);
  input.insert(input.end(), data, data + size);
  std::array<std::uint8_t, kTagBytes> tag{};
  unsigned int length = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), input.data(), input.size(), tag.data(), &length);
  return tag;
}

}  // namespace

void Seal(const std::vector<std::uint8_t>& key, const std::string& channel, std::vector<std::uint8_t>* bytes) {
  const auto tag = Tag(key, channel, bytes->data(), bytes->size());
  bytes->insert(bytes->end(), tag.begin(), tag.end());
}

bool Open(const std::vector<std::uint8_t>& key, const std::string& channel, const std::uint8_t* data, std::size_t size,
          std::size_t* payload_size) {
  if (size < kTagBytes) return false;
  const std::size_t n = size - kTagBytes;
  const auto want = Tag(key, channel, data, n);
  if (CRYPTO_memcmp(want.data(), data + n, kTagBytes) != 0) return false;
  *payload_size = n;
  return true;
}

}  // namespace asapp::lcm_auth
