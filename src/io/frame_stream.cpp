#include "fpps/frame_stream.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

#include "fpps/io.h"

namespace fpps {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "frame streams' floats are read in the host's order");

constexpr char kMagic[8] = {'F', 'P', 'P', 'S', 'F', 'S', '0', '1'};
constexpr std::uint32_t kHasTimes = 1;
// Bounds that no real recording reaches; past them the header is corrupt.
constexpr std::uint64_t kMaxPoints = std::uint64_t(1) << 28;
constexpr std::uint32_t kMaxName = 4096;
constexpr std::uint64_t kMaxFrames = std::uint64_t(1) << 22;  // five days of a 10 Hz sensor

template <typename T>
T fromLittleEndian(const unsigned char* b) {
  std::uint64_t v = 0;
  for (std::size_t k = 0; k < sizeof(T); ++k) v |= std::uint64_t(b[k]) << (8 * k);
  T out;
  std::memcpy(&out, &v, sizeof(T));
  return out;
}

}  // namespace

FrameStreamReader::FrameStreamReader(std::FILE* in, std::string name) : in_(in), name_(std::move(name)) {
  unsigned char header[20];
  const std::size_t got = std::fread(header, 1, sizeof header, in_);
  if (got < sizeof kMagic || std::memcmp(header, kMagic, sizeof kMagic) != 0)
    throw IoError(name_ + ": not an fpps frame stream (its first bytes are not FPPSFS01)");
  if (got < sizeof header) throw IoError(name_ + ": frame stream ends early in its header");
  const auto frames = fromLittleEndian<std::uint64_t>(header + 8);
  if (frames > kMaxFrames)
    throw IoError(name_ + ": frame stream header: " + std::to_string(frames) + " frames, over the " +
                  std::to_string(kMaxFrames) + " one stream may hold (split the recording)");
  count_ = std::size_t(frames);
  const auto length = fromLittleEndian<std::uint32_t>(header + 16);
  if (length > kMaxName) throw IoError(name_ + ": frame stream header: a name of " + std::to_string(length) + " bytes");
  sequence_name_.resize(length);
  if (std::fread(sequence_name_.data(), 1, length, in_) != length)
    throw IoError(name_ + ": frame stream ends early in its header");
}

void FrameStreamReader::readExactly(void* out, std::size_t bytes, const char* what) {
  if (std::fread(out, 1, bytes, in_) == bytes) return;
  const std::string why = std::ferror(in_) ? std::string(std::strerror(errno)) : "ends early";
  throw IoError(name_ + ": frame stream " + why + " in the " + what + " of frame " + std::to_string(read_) + " of " +
                std::to_string(count_));
}

std::vector<float> FrameStreamReader::readFloats(std::size_t count, const char* what) {
  // In blocks, so that a corrupt count fails at the stream's end, not in an allocation.
  constexpr std::size_t kBlock = std::size_t(1) << 20;
  std::vector<float> out;
  for (std::size_t done = 0; done < count;) {
    const std::size_t take = std::min(kBlock, count - done);
    out.resize(done + take);
    readExactly(out.data() + done, take * sizeof(float), what);
    done += take;
  }
  return out;
}

StampedScan FrameStreamReader::next() {
  if (read_ >= count_)
    throw IoError(name_ + ": frame stream has " + std::to_string(count_) + " frames; frame " + std::to_string(read_) +
                  " asked");
  unsigned char head[24];
  readExactly(head, sizeof head, "head");
  const auto points = fromLittleEndian<std::uint64_t>(head + 8);
  const auto flags = fromLittleEndian<std::uint32_t>(head + 16);
  if (points > kMaxPoints || (flags & ~kHasTimes) != 0 || fromLittleEndian<std::uint32_t>(head + 20) != 0)
    throw IoError(name_ + ": frame stream: frame " + std::to_string(read_) + " has a corrupt head (" +
                  std::to_string(points) + " points, flags " + std::to_string(flags) + ")");
  const std::size_t n = std::size_t(points);
  StampedScan scan;
  scan.stamp_ns = fromLittleEndian<std::int64_t>(head);
  const std::vector<float> xyz = readFloats(3 * n, "points");
  scan.points = PointCloud::fromBuffer(xyz.data(), n, 3);
  if (flags & kHasTimes) scan.times = readFloats(n, "times");
  ++read_;
  return scan;
}

Sequence readFrameStream(std::FILE* in, const std::string& name) {
  auto reader = std::make_shared<FrameStreamReader>(in, name);
  Sequence s;
  s.name = reader->sequenceName().empty() ? name : reader->sequenceName();
  s.scans.resize(reader->frameCount());  // no files: one unnamed entry a frame
  s.reader = [reader, name](std::size_t i) {
    if (i < reader->framesRead())
      throw IoError(name + ": frame stream: frame " + std::to_string(i) + " was already read (streams go forward)");
    while (reader->framesRead() < i) reader->next();
    return reader->next();
  };
  return s;
}

}  // namespace fpps
