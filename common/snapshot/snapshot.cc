#include "common/snapshot/snapshot.h"

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>

#include "common/snapshot/snapshot.pb.h"

namespace iac::snapshot {

namespace {

constexpr std::string_view kMagic("IACSNAP\n", 8);
constexpr std::size_t kHeader = kMagic.size() + 4;

template <class T, class R>
std::vector<T> Vec(const R& r) {
  return std::vector<T>(r.begin(), r.end());
}

// ---- to the message ----------------------------------------------------------

void PutSplit(const SplitEvent& e, const Owners& l, const Owners& r, proto::Split* p) {
  p->set_step(e.step);
  p->set_parent(e.parent);
  p->set_left(e.left);
  p->set_right(e.right);
  p->set_dim(e.dim);
  p->set_cut(e.cut);
  p->set_left_count(e.left_count);
  p->set_right_count(e.right_count);
  *p->mutable_left_owners() = {l.begin(), l.end()};
  *p->mutable_right_owners() = {r.begin(), r.end()};
}

void PutHeld(const Learner::RegionState& st, proto::HeldRegion* p) {
  p->set_region(st.region);
  *p->mutable_rows() = {st.rows.begin(), st.rows.end()};
  proto::ErrorWindow* w = p->mutable_errors();
  *w->mutable_ring() = {st.errors.ring.begin(), st.errors.ring.end()};
  w->set_count(st.errors.count);
  w->set_recent_sum(st.errors.recent_sum);
  w->set_older_sum(st.errors.older_sum);
  p->set_retry_at(st.retry_at);
}

proto::Snapshot ToMessage(const PredictorSnapshot& s) {
  proto::Snapshot m;
  m.set_run_id(s.run_id);
  m.set_step(s.shard.step);
  m.set_instance(s.instance);
  m.set_instances(s.instances);
  m.set_world(s.world);
  m.set_sm_dim(s.sm_dim);
  m.set_sensor_dim(s.sensor_dim);
  const Learner::Snapshot& l = s.shard.learner;
  for (std::size_t i = 0; i < l.splits.size(); ++i) {
    PutSplit(l.splits[i], s.shard.left_owners.at(i), s.shard.right_owners.at(i), m.add_splits());
  }
  for (const Learner::RegionState& st : l.held) PutHeld(st, m.add_held());
  for (const RegionValue& v : l.table) {
    proto::RegionValue* p = m.add_table();
    p->set_progress(v.progress);
    p->set_mean_error(v.mean_error);
    p->set_errors(v.errors);
    *p->mutable_mean_outcome() = {v.mean_outcome.begin(), v.mean_outcome.end()};
  }
  m.set_exemplars(l.exemplars);
  if (l.next_left) m.set_next_left(*l.next_left);
  *m.mutable_monolithic_rows() = {l.monolithic_rows.begin(), l.monolithic_rows.end()};
  for (const StatsMark& st : s.stats) {
    proto::RegionStatsMark* p = m.add_stats();
    p->set_region(st.region);
    p->set_step(st.step);
    p->set_step_samples(st.step_samples);
  }
  return m;
}

// ---- from the message --------------------------------------------------------

Learner::RegionState GetHeld(const proto::HeldRegion& p) {
  Learner::RegionState st;
  st.region = p.region();
  st.rows = Vec<float>(p.rows());
  st.errors.ring = Vec<double>(p.errors().ring());
  st.errors.count = p.errors().count();
  st.errors.recent_sum = p.errors().recent_sum();
  st.errors.older_sum = p.errors().older_sum();
  st.retry_at = static_cast<std::size_t>(p.retry_at());
  return st;
}

PredictorSnapshot FromMessage(const proto::Snapshot& m) {
  PredictorSnapshot s;
  s.run_id = m.run_id();
  s.shard.step = m.step();
  s.instance = m.instance();
  s.instances = m.instances();
  s.world = m.world();
  s.sm_dim = m.sm_dim();
  s.sensor_dim = m.sensor_dim();
  Learner::Snapshot& l = s.shard.learner;
  for (const proto::Split& p : m.splits()) {
    l.splits.push_back(SplitEvent{p.step(), p.parent(), p.left(), p.right(), p.dim(), p.cut(),
                                  p.left_count(), p.right_count()});
    s.shard.left_owners.push_back(Vec<std::uint32_t>(p.left_owners()));
    s.shard.right_owners.push_back(Vec<std::uint32_t>(p.right_owners()));
  }
  for (const proto::HeldRegion& p : m.held()) l.held.push_back(GetHeld(p));
  for (const proto::RegionValue& p : m.table()) {
    l.table.push_back(
        RegionValue{p.progress(), p.mean_error(), p.errors(), Vec<float>(p.mean_outcome())});
  }
  l.exemplars = m.exemplars();
  if (m.has_next_left()) l.next_left = m.next_left();
  l.monolithic_rows = Vec<float>(m.monolithic_rows());
  for (const proto::RegionStatsMark& p : m.stats()) {
    s.stats.push_back(StatsMark{p.region(), p.step(), p.step_samples()});
  }
  return s;
}

std::string Errno(const std::string& what, const std::filesystem::path& path) {
  return "cannot " + what + " " + path.string() + ": " + std::strerror(errno);
}

// Writes all of `bytes` to `fd`, fsyncs and closes it; throws SnapshotError.
void WriteFd(int fd, std::string_view bytes, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string e = Errno("write", path);
      ::close(fd);
      throw SnapshotError(e);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const std::string e = Errno("fsync", path);
    ::close(fd);
    throw SnapshotError(e);
  }
  if (::close(fd) != 0) throw SnapshotError(Errno("close", path));
}

}  // namespace

std::string Encode(const PredictorSnapshot& s) {
  const std::string content = ToMessage(s).SerializeAsString();
  std::string out(kMagic);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((kVersion >> (8 * i)) & 0xFF));
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, 1);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 1);
  out.resize(kHeader + ZSTD_compressBound(content.size()));
  const std::size_t n = ZSTD_compress2(cctx, out.data() + kHeader, out.size() - kHeader,
                                       content.data(), content.size());
  ZSTD_freeCCtx(cctx);
  if (ZSTD_isError(n)) throw SnapshotError(std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(kHeader + n);
  return out;
}

PredictorSnapshot Decode(std::string_view bytes, std::size_t max_content) {
  if (bytes.size() < kHeader || bytes.substr(0, kMagic.size()) != kMagic) {
    throw SnapshotError("not a snapshot: it does not start with \"IACSNAP\\n\" and a version");
  }
  std::uint32_t version = 0;
  for (int i = 0; i < 4; ++i) {
    version |= static_cast<std::uint32_t>(
                   static_cast<unsigned char>(bytes[8 + static_cast<std::size_t>(i)]))
               << (8 * i);
  }
  if (version != kVersion) {
    throw SnapshotError("snapshot format version " + std::to_string(version) +
                        ", this build reads version " + std::to_string(kVersion));
  }
  const std::string_view frame = bytes.substr(kHeader);
  const std::size_t framed = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
  if (ZSTD_isError(framed)) {
    throw SnapshotError(std::string("truncated or corrupt (zstd: ") + ZSTD_getErrorName(framed) +
                        ")");
  }
  if (framed != frame.size()) {
    throw SnapshotError(std::to_string(frame.size() - framed) + " bytes after the zstd frame");
  }
  const unsigned long long size = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN || size > max_content) {
    throw SnapshotError("the zstd frame declares no content size, or one above " +
                        std::to_string(max_content) + " bytes");
  }
  std::string content(static_cast<std::size_t>(size), '\0');
  const std::size_t n = ZSTD_decompress(content.data(), content.size(), frame.data(), frame.size());
  if (ZSTD_isError(n) || n != content.size()) {
    throw SnapshotError(std::string("corrupt (zstd: ") +
                        (ZSTD_isError(n) ? ZSTD_getErrorName(n) : "short content") + ")");
  }
  proto::Snapshot m;
  if (!m.ParseFromString(content)) {
    throw SnapshotError("corrupt: the content is no iac.snapshot.Snapshot message");
  }
  return FromMessage(m);
}

void WriteAtomically(const std::filesystem::path& path, std::string_view bytes) {
  const std::filesystem::path dir = path.parent_path().empty() ? "." : path.parent_path();
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw SnapshotError(Errno("create", tmp));
  try {
    WriteFd(fd, bytes, tmp);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      throw SnapshotError(Errno("rename " + tmp.string() + " to", path));
    }
  } catch (const SnapshotError&) {
    ::unlink(tmp.c_str());
    throw;
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw SnapshotError(Errno("open the directory", dir));
  const int rc = ::fsync(dfd);
  ::close(dfd);
  if (rc != 0) throw SnapshotError(Errno("fsync the directory", dir));
}

PredictorSnapshot ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SnapshotError(Errno("open", path));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw SnapshotError(Errno("read", path));
  try {
    return Decode(bytes);
  } catch (const SnapshotError& e) {
    throw SnapshotError(path.string() + ": " + e.what());
  }
}

std::filesystem::path FileOf(const std::filesystem::path& dir, std::uint64_t step) {
  char name[40];
  std::snprintf(name, sizeof name, "snapshot-%012llu.iacsnap",
                static_cast<unsigned long long>(step));
  return dir / name;
}

std::vector<Listed> List(const std::filesystem::path& dir) {
  static const std::regex name("snapshot-([0-9]{12})\\.iacsnap");
  std::vector<Listed> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string f = e.path().filename().string();
    if (std::regex_match(f, m, name)) out.push_back({std::stoull(m[1].str()), e.path()});
  }
  std::sort(out.begin(), out.end(),
            [](const Listed& a, const Listed& b) { return a.step > b.step; });
  return out;
}

void Prune(const std::filesystem::path& dir, std::size_t keep) {
  const std::vector<Listed> all = List(dir);
  std::error_code ec;
  for (std::size_t i = keep; i < all.size(); ++i) std::filesystem::remove(all[i].path, ec);
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("snapshot-", 0) == 0 && f.size() > 4 && f.substr(f.size() - 4) == ".tmp") {
      std::filesystem::remove(e.path(), ec);
    }
  }
}

}  // namespace iac::snapshot
