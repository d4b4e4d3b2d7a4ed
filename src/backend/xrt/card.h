#pragma once
// What the xrt backend asks of an Alveo card, without XRT's types: device
// memory per compute unit and kernel argument, a launch with the arguments'
// bytes, a wait. xrt_card.cpp implements it on XRT's native API; the tests
// implement it on the HLS C++ kernel run natively (XrtThroughHlsModel), so
// the host's buffers, argument bytes and per-unit split reach a real
// nn_accumulate in CI.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "backend/xrt/kernel_args.h"
#include "fpps/backend.h"

namespace fpps::xrt_card {

// A value argument's bytes, as XRT's set_arg copies them (buffers: empty).
using ArgumentBytes = std::array<std::vector<std::uint8_t>, xrt_args::count>;

class Card {
 public:
  virtual ~Card() = default;
  virtual std::size_t units() const = 0;
  virtual std::string describe() const = 0;
  // Allocates unit u's buffer for argument `arg` (bytes long, in the banks
  // the xclbin connects it to) and fills it from `data` where given.
  virtual void upload(std::size_t unit, int arg, const void* data, std::size_t bytes) = 0;
  virtual void download(std::size_t unit, int arg, void* data, std::size_t bytes) = 0;
  // Starts unit u: its buffers, and `values` for the value arguments.
  virtual void start(std::size_t unit, const ArgumentBytes& values) = 0;
  // Waits for every started unit; past the timeout it aborts those still
  // running and throws, the error saying how to reset the card.
  virtual void wait(std::chrono::milliseconds timeout) = 0;
};

// XRT's card tool, by release: xbutil up to XRT 2024.2, xrt-smi from 2025.1
// (xbutil gone from 2025.2). `verb` e.g. "examine".
inline std::string cardTool(const std::string& verb) {
  return "'xrt-smi " + verb + "' (XRT 2025.1 and later; 'xbutil " + verb + "' before)";
}

// The advice a hung, aborted run ends with; the backend refuses further runs
// on seeing it. XRT resets a card only once no process holds it.
inline std::string resetAdvice(const std::string& bdf) {
  return "reset the card with " + cardTool("reset --device " + bdf) +
         " once this process has exited (no process may hold the card), then run again";
}
constexpr const char* kResetAdviceStart = "reset the card with ";

// The card of `options` (device index, xclbin), its kernel checked against
// this host's argument table; throws with advice when any step fails.
std::unique_ptr<Card> openXrtCard(const BackendOptions& options);

}  // namespace fpps::xrt_card
