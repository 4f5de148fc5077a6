// Developer tool: wraps a file in a blosc (scf1) container with zstd blocks, as the repository
// stores its data files over 8 MB (data/README.md), or unwraps one.
// Usage: scf_pack IN OUT        (pack)
//        scf_pack -d IN OUT     (unpack)
#include <cstdio>
#include <cstring>
#include <exception>

#include "hair/io/file_util.h"
#include "scf.h"

int main(int argc, char** argv) {
  const bool unpack = argc == 4 && std::strcmp(argv[1], "-d") == 0;
  if (argc != 3 && !unpack) {
    std::fprintf(stderr, "usage: scf_pack [-d] IN OUT\n");
    return 2;
  }
  const char* in = argv[argc - 2];
  const char* out = argv[argc - 1];
  try {
    const std::vector<std::uint8_t> bytes = hair::io::read_file_bytes(in);
    hair::io::write_file_atomic(
        out, unpack ? hair::io::scf::decompress(bytes)
                    : hair::io::scf::compress(bytes, hair::io::scf::Codec::Zstd));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scf_pack: %s: %s\n", in, e.what());
    return 1;
  }
  return 0;
}
