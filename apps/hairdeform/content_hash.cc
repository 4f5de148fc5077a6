#include "content_hash.h"

#include <openssl/evp.h>

#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "hair/io/error.h"

namespace hair::app {

struct ContentHash::Context {
  EVP_MD_CTX* md = nullptr;
};

ContentHash::ContentHash() : context_(new Context) {
  context_->md = EVP_MD_CTX_new();
  if (context_->md == nullptr || EVP_DigestInit_ex(context_->md, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(context_->md);
    delete context_;
    throw std::runtime_error("SHA-256 is not available (OpenSSL)");
  }
}

ContentHash::~ContentHash() {
  EVP_MD_CTX_free(context_->md);
  delete context_;
}

void ContentHash::update(const void* data, std::size_t size) {
  if (EVP_DigestUpdate(context_->md, data, size) != 1) throw std::runtime_error("SHA-256 failed");
}

void ContentHash::add_text(std::string_view text) {
  const std::uint64_t size = text.size();
  update(&size, sizeof(size));
  update(text.data(), text.size());
}

void ContentHash::add_file(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw io::IoError(path.string(), "no such file");
  std::ifstream in(path, std::ios::binary);
  std::error_code error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, error);
  if (!in || error) throw io::IoError(path.string(), "cannot be read");
  const std::uint64_t size = bytes;
  update(&size, sizeof(size));
  std::vector<char> buffer(std::size_t(1) << 20);
  std::uint64_t done = 0;
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    const std::streamsize got = in.gcount();
    if (got > 0) update(buffer.data(), std::size_t(got));
    done += std::uint64_t(got);
  }
  if (done != size) throw io::IoError(path.string(), "changed while it was read");
}

std::string ContentHash::hex() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_DigestFinal_ex(context_->md, digest, &length) != 1)
    throw std::runtime_error("SHA-256 failed");
  static const char* digits = "0123456789abcdef";
  std::string text;
  for (unsigned int i = 0; i < length; ++i) {
    text += digits[digest[i] >> 4];
    text += digits[digest[i] & 15];
  }
  return text;
}

}  // namespace hair::app
