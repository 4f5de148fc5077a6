#include "hair/io/file_util.h"

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>

#include "hair/io/error.h"
#include "write_buffers.h"

namespace hair::io {
namespace fs = std::filesystem;

std::vector<std::uint8_t> read_file_bytes(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path, "no such file");
  if (fs::is_directory(path, ec)) throw IoError(path, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, std::string("cannot open: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError(path, "cannot determine the file size");
  in.seekg(0);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    throw IoError(path, "read failed");
  }
  return bytes;
}

namespace {

/// The buffers given back by PooledBytes, largest capacity last.
struct BufferPool {
  /// Enough for the buffers of one write (payload and packed file) and a second writer at the
  /// same time; more are freed when given back, the smallest first.
  static constexpr std::size_t kKept = 4;
  /// At most this many bytes stay allocated between writes (the largest buffers are kept
  /// within it): a bound for grooms whose files run to gigabytes.
  static constexpr std::size_t kKeptBytes = std::size_t{2} << 30;
  std::mutex mutex;
  std::vector<std::vector<std::uint8_t>> buffers;
};

BufferPool& buffer_pool() {
  static BufferPool pool;
  return pool;
}

}  // namespace

PooledBytes::PooledBytes() {
  BufferPool& pool = buffer_pool();
  const std::lock_guard<std::mutex> lock(pool.mutex);
  if (!pool.buffers.empty()) {
    bytes_ = std::move(pool.buffers.back());
    pool.buffers.pop_back();
  }
}

PooledBytes::~PooledBytes() {
  if (bytes_.capacity() == 0) return;
  BufferPool& pool = buffer_pool();
  const std::lock_guard<std::mutex> lock(pool.mutex);
  auto& kept = pool.buffers;
  const auto at = std::lower_bound(
      kept.begin(), kept.end(), bytes_.capacity(),
      [](const std::vector<std::uint8_t>& b, std::size_t c) { return b.capacity() < c; });
  kept.insert(at, std::move(bytes_));
  std::size_t total = 0;
  for (const auto& b : kept) total += b.capacity();
  while (!kept.empty() && (kept.size() > BufferPool::kKept || total > BufferPool::kKeptBytes)) {
    // The smallest go first, unless the largest alone exceeds the byte bound.
    const auto drop =
        kept.back().capacity() > BufferPool::kKeptBytes ? kept.end() - 1 : kept.begin();
    total -= drop->capacity();
    kept.erase(drop);
  }
}

namespace {

fs::path temporary_beside(const fs::path& path) {
  // Unique per process and call so that parallel writers never share a temporary name.
  static thread_local std::mt19937_64 rng(std::random_device{}() ^ static_cast<unsigned>(getpid()));
  char suffix[32];
  std::snprintf(suffix, sizeof(suffix), ".tmp%08llx",
                static_cast<unsigned long long>(rng() & 0xffffffffULL));
  fs::path tmp = path;
  tmp += suffix;
  return tmp;
}

void ensure_parent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw IoError(path, "cannot create folder " + parent.string() + ": " + ec.message());
}

}  // namespace

namespace {

/// Temporary files being written, for the termination handler: fixed slots, so that the handler
/// reads them without locks or allocation (async-signal-safe). A slot is claimed (1), its path
/// written, then marked in use (2); the handler removes the files of slots in use.
struct TemporarySlot {
  std::atomic<int> state{0};
  char path[4096];
};
TemporarySlot g_temporaries[64];

/// Registers a temporary file with the termination handler for its lifetime. With every slot
/// taken (more than 64 files written at once) the file is written unregistered.
class LiveTemporary {
 public:
  explicit LiveTemporary(const fs::path& path) {
    const std::string& s = path.native();
    if (s.size() >= sizeof(TemporarySlot::path)) return;
    for (TemporarySlot& slot : g_temporaries) {
      int expected = 0;
      if (!slot.state.compare_exchange_strong(expected, 1, std::memory_order_acquire)) continue;
      std::memcpy(slot.path, s.c_str(), s.size() + 1);
      slot.state.store(2, std::memory_order_release);
      slot_ = &slot;
      return;
    }
  }
  ~LiveTemporary() {
    if (slot_ != nullptr) slot_->state.store(0, std::memory_order_release);
  }
  LiveTemporary(const LiveTemporary&) = delete;
  LiveTemporary& operator=(const LiveTemporary&) = delete;

 private:
  TemporarySlot* slot_ = nullptr;
};

extern "C" void remove_temporaries_and_die(int signal_number) {
  for (TemporarySlot& slot : g_temporaries) {
    if (slot.state.load(std::memory_order_acquire) == 2) ::unlink(slot.path);
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

void remove_temporaries_on_termination() {
  for (const int s : {SIGTERM, SIGINT, SIGHUP}) std::signal(s, remove_temporaries_and_die);
}

void write_via_temporary(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  ensure_parent(path);
  const fs::path tmp = temporary_beside(path);
  const LiveTemporary live(tmp);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(path, "cannot move the finished file into place: " + ec.message());
  }
}

void write_file_atomic(const fs::path& path, std::span<const std::uint8_t> bytes) {
  write_via_temporary(path, [&](const fs::path& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) throw IoError(path, std::string("cannot write: ") + std::strerror(errno));
    const bool ok = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) throw IoError(path, std::string("write failed: ") + std::strerror(errno));
  });
}

void write_file_atomic(const fs::path& path, const std::string& text) {
  write_file_atomic(path, std::span<const std::uint8_t>(
                              reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::string format_suffix(const fs::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* dbl : {".bgeo.sc", ".geo.sc", ".bgeo.gz", ".geo.gz", ".pc2.sc"}) {
    const std::string d = dbl;
    if (name.size() > d.size() && name.compare(name.size() - d.size(), d.size(), d) == 0) return d;
  }
  const std::size_t dot = name.rfind('.');
  return dot == std::string::npos ? std::string() : name.substr(dot);
}

}  // namespace hair::io
