// SHA-256 digests (hex) for content hashes of stages and for the sha256 of every output in a manifest.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace ivorybill {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, std::size_t bytes);
  void update(std::string_view text) { update(text.data(), text.size()); }
  std::string hex_digest();  // finishes the digest; call once

 private:
  struct State;
  std::unique_ptr<State> state_;
};

std::string sha256_hex(std::string_view data);
std::string sha256_file(const std::filesystem::path& path);  // throws IOError

}  // namespace ivorybill
