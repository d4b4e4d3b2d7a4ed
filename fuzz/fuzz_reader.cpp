// libFuzzer target for one reader, chosen at build time by FPPS_FUZZ_READER:
// every input must parse or throw IoError - never crash, hang or overrun.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "fpps/frame_stream.h"
#include "fpps/io.h"
#include "fpps/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
#if FPPS_FUZZ_READER == 1
    fpps::parseKittiBin(bytes, "fuzz.bin");
#elif FPPS_FUZZ_READER == 2
    try {
      fpps::parsePcd(bytes, "fuzz.pcd");
    } catch (const fpps::IoError&) {
    }
    try {
      fpps::parsePcdTimes(bytes, "fuzz.pcd");
    } catch (const fpps::IoError&) {
    }
    fpps::parsePcdNormals(bytes, "fuzz.pcd");
#elif FPPS_FUZZ_READER == 3
    fpps::parsePly(bytes, "fuzz.ply");
#elif FPPS_FUZZ_READER == 4
    fpps::parseKittiPoses(bytes, "poses.txt");
#elif FPPS_FUZZ_READER == 5
    fpps::parseKittiCalibTr(bytes, "calib.txt");
    fpps::parseTimes(bytes, "times.txt");
#elif FPPS_FUZZ_READER == 6
    fpps::parseMatrix(bytes, "init.txt");
#elif FPPS_FUZZ_READER == 7
    std::FILE* in = fmemopen(const_cast<std::uint8_t*>(data), size, "rb");
    if (!in) return 0;
    try {
      const fpps::Sequence s = fpps::readFrameStream(in, "fuzz stream");
      for (std::size_t i = 0; i < s.scans.size(); ++i) s.readScan(i);
    } catch (const fpps::IoError&) {
    }
    std::fclose(in);
#endif
  } catch (const fpps::IoError&) {
  }
  return 0;
}
