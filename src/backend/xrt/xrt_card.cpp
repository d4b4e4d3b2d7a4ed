// The Card on XRT's native C++ API (XRT 2.13+, Debian's libxrt-dev or AMD's).
#include <experimental/xrt_xclbin.h>
#include <xrt/xrt_bo.h>
#include <xrt/xrt_device.h>
#include <xrt/xrt_kernel.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <stdexcept>

#include "backend/xrt/card.h"

namespace fpps::xrt_card {
namespace {

namespace arg = xrt_args;

// Buffer sizes in whole 4 KiB pages: XRT allocates page-aligned host memory
// for them, and aligned_alloc wants sizes that are multiples of the alignment.
std::size_t pages(std::size_t bytes) {
  return (std::max<std::size_t>(bytes, 1) + 4095) / 4096 * 4096;
}

[[noreturn]] void fail(const std::string& what, const std::exception& e, const std::string& advice) {
  throw std::runtime_error("fpps: xrt: " + what + " failed: " + e.what() + (advice.empty() ? "" : " (" + advice + ")"));
}

std::string kind(bool buffer, std::size_t bytes) {
  return buffer ? "a buffer" : "a " + std::to_string(bytes) + "-byte value";
}

// The xclbin's nn_accumulate takes what this host passes, argument by
// argument (an xclbin built from another version of the kernel would read
// values as addresses); returns its compute units' names.
std::vector<std::string> checkKernel(const std::string& path) {
  const xrt::xclbin xclbin(path);
  const xrt::xclbin::kernel k = xclbin.get_kernel("nn_accumulate");
  if (!k) throw std::runtime_error("fpps: xrt: " + path + " holds no kernel nn_accumulate");
  const std::vector<xrt::xclbin::arg> args = k.get_args();
  if (args.size() != arg::count)
    throw std::runtime_error("fpps: xrt: " + path + ": nn_accumulate takes " + std::to_string(args.size()) +
                             " arguments, this host passes " + std::to_string(int(arg::count)));
  for (int i = 0; i < arg::count; ++i) {
    const xrt::xclbin::arg& a = args[std::size_t(i)];
    const bool buffer = a.get_host_type().find('*') != std::string::npos || !a.get_mems().empty();
    const arg::KernelArg& want = arg::kArgs[i];
    if (buffer != want.buffer || (!buffer && a.get_size() != want.bytes))
      throw std::runtime_error("fpps: xrt: " + path + ": nn_accumulate's argument " + std::to_string(i) + " (" +
                               a.get_name() + ") is " + kind(buffer, a.get_size()) + ", this host passes " +
                               kind(want.buffer, want.bytes) + " (" + want.name +
                               "): rebuild the xclbin from this version's kernels");
  }
  std::vector<std::string> units;
  for (const xrt::xclbin::ip& cu : k.get_cus()) {
    const std::string name = cu.get_name();  // "nn_accumulate:nn_accumulate_1"
    units.push_back(name.substr(name.find(':') + 1));
  }
  if (units.empty()) throw std::runtime_error("fpps: xrt: " + path + ": nn_accumulate has no compute unit");
  return units;
}

// One compute unit: its kernel handle (bound to that unit's banks) and its buffers.
struct Unit {
  std::string name;
  xrt::kernel kernel;
  std::map<int, xrt::bo> buffers;  // by argument index
};

class XrtCard : public Card {
 public:
  explicit XrtCard(const BackendOptions& options) : path_(options.binary) {
    unsigned index = 0;
    try {
      index = options.device.empty() ? 0u : unsigned(std::stoul(options.device));
    } catch (const std::exception&) {
      throw std::invalid_argument("fpps: xrt: device must be an index (0, 1, ...), got '" + options.device + "'");
    }
    std::vector<std::string> names;
    try {
      names = checkKernel(path_);
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).rfind("fpps: ", 0) == 0) throw;
      fail("reading " + path_, e, "is it an xclbin?");
    }
    try {
      device_ = xrt::device(index);
    } catch (const std::exception& e) {
      fail("opening device " + std::to_string(index), e,
           "is an Alveo card installed? check with " + cardTool("examine"));
    }
    try {
      uuid_ = device_.load_xclbin(path_);
    } catch (const std::exception& e) {
      fail("loading " + path_, e, "was it built for this card's platform? " + cardTool("examine") + " names it");
    }
    for (const std::string& name : names) {
      try {  // one handle per unit: XRT gives a shared handle the first unit's banks only
        units_.push_back({name, xrt::kernel(device_, uuid_, "nn_accumulate:{" + name + "}"), {}});
      } catch (const std::exception& e) {
        fail("opening compute unit " + name, e, "");
      }
    }
    runs_.resize(units_.size());
  }

  std::size_t units() const override { return units_.size(); }
  std::string describe() const override { return path_; }

  void upload(std::size_t u, int a, const void* data, std::size_t bytes) override {
    Unit& unit = units_.at(u);
    try {
      // A buffer already large enough is written in place: the partials are cleared before every run, and a
      // device allocation per iteration would cost more than the run's transfers.
      auto it = unit.buffers.find(a);
      if (it == unit.buffers.end() || it->second.size() < pages(bytes))
        it = unit.buffers.insert_or_assign(a, xrt::bo(device_, pages(bytes), unit.kernel.group_id(a))).first;
      if (data && bytes) it->second.write(data, bytes, 0);
      if (data) it->second.sync(XCL_BO_SYNC_BO_TO_DEVICE);
    } catch (const std::exception& e) {
      fail(std::string("uploading ") + arg::kArgs[a].name + " to " + unit.name, e,
           "HBM bank of the xclbin's connectivity too small?");
    }
  }

  void download(std::size_t u, int a, void* data, std::size_t bytes) override {
    xrt::bo& bo = units_.at(u).buffers.at(a);
    bo.sync(XCL_BO_SYNC_BO_FROM_DEVICE);
    bo.read(data, bytes, 0);
  }

  void start(std::size_t u, const ArgumentBytes& values) override {
    Unit& unit = units_.at(u);
    try {
      xrt::run r(unit.kernel);
      for (int a = 0; a < arg::count; ++a) {
        if (arg::kArgs[a].buffer)
          r.set_arg(a, unit.buffers.at(a));
        else
          r.set_arg(a, static_cast<const void*>(values[std::size_t(a)].data()),
                    std::size_t(values[std::size_t(a)].size()));
      }
      r.start();  // the units run side by side
      runs_[u] = std::move(r);
    } catch (const std::exception& e) {
      abortAll();
      fail("starting nn_accumulate on " + unit.name, e, "");
    }
  }

  void wait(std::chrono::milliseconds timeout) override {
    for (std::size_t u = 0; u < runs_.size(); ++u) {
      if (!runs_[u]) continue;
      const auto state = runs_[u].wait(timeout);
      if (state == ERT_CMD_STATE_COMPLETED) {
        runs_[u] = {};
        continue;
      }
      abortAll();  // leave no run on the card
      throw std::runtime_error("fpps: xrt: nn_accumulate on " + units_[u].name + " ended in state " +
                               std::to_string(int(state)) + " after at most " + std::to_string(timeout.count()) +
                               " ms (FPPS_XRT_TIMEOUT_S sets the limit) and was aborted; XRT now treats the compute "
                               "unit as hung: " +
                               resetAdvice(bdf()));
    }
  }

 private:
  void abortAll() {
    for (xrt::run& r : runs_)
      if (r) {
        try {
          r.abort();
        } catch (const std::exception&) {  // already finished or gone: nothing left to stop
        }
        r = {};
      }
  }
  std::string bdf() const {
    try {
      return device_.get_info<xrt::info::device::bdf>();
    } catch (const std::exception&) {
      return "<BDF from xrt-smi/xbutil examine>";
    }
  }

  std::string path_;
  xrt::device device_;
  xrt::uuid uuid_;
  std::vector<Unit> units_;
  std::vector<xrt::run> runs_;
};

}  // namespace

std::unique_ptr<Card> openXrtCard(const BackendOptions& options) {
  return std::make_unique<XrtCard>(options);
}

}  // namespace fpps::xrt_card
