// The replay driver of the fuzz targets in the normal (GCC) builds: feeds
// every regular file under the given paths (directories are walked
// recursively, in sorted order; files whose name starts with '.' are
// skipped) to LLVMFuzzerTestOneInput, once each, as libFuzzer would replay
// a corpus. A target that crashes, aborts or trips a sanitizer ends the
// process; otherwise it prints the count of inputs and exits 0. A path that
// does not exist is a usage error (exit 2). docs/fuzzing.md.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

// The regular files at or under `p`, sorted; dotfiles left out.
std::vector<fs::path> InputsUnder(const fs::path& p) {
  std::vector<fs::path> files;
  if (fs::is_regular_file(p)) return {p};
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(p)) {
    if (e.is_regular_file() && e.path().filename().string().rfind('.', 0) != 0) {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Runs the target on the bytes of `file`; false if it cannot be read.
bool Replay(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  // A copy of exactly the file's size, as libFuzzer passes it (so that
  // AddressSanitizer sees a read past the end).
  std::vector<std::uint8_t> input(bytes.begin(), bytes.end());
  LLVMFuzzerTestOneInput(input.empty() ? nullptr : input.data(), input.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::printf("usage: %s PATH...\nReplays every file under each PATH through the fuzz target.\n",
                argv[0]);
    return argc < 2 ? 2 : 0;
  }
  std::size_t count = 0;
  for (int i = 1; i < argc; ++i) {
    std::error_code ec;
    if (!fs::exists(argv[i], ec)) {
      std::fprintf(stderr, "%s: error: %s does not exist\n", argv[0], argv[i]);
      return 2;
    }
    for (const fs::path& f : InputsUnder(argv[i])) {
      if (!Replay(f)) {
        std::fprintf(stderr, "%s: error: cannot read %s\n", argv[0], f.c_str());
        return 1;
      }
      ++count;
    }
  }
  std::printf("replayed %zu inputs\n", count);
  return 0;
}
