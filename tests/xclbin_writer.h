#pragma once
// Writes a minimal xclbin2 container describing fpps's nn_accumulate kernel
// (one or more compute units)
// (memory topology, IP layout, connectivity, kernel metadata) with no
// bitstream: enough for XRT's noop shim to load it and run the host code
// end to end. Debian's xclbinutil is a broken wrapper, so tests make their own.
#include <xclbin.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "backend/xrt/kernel_args.h"

namespace fpps::test {

struct XclbinShape {
  int compute_units = 1;
  // Declare r0..scales as buffers, as an xclbin built from an HLS wrapper
  // that took float[4] arrays (m_axi pointers) would.
  bool value_arguments_as_buffers = false;
};

// nn_accumulate's arguments come from the host's own table
// (src/backend/xrt/kernel_args.h); compute unit c has its buffers in HBM
// pseudo-channels 8c .. 8c+6, as the generated link config maps them.
inline void writeNoopXclbin(const std::string& path, const XclbinShape& shape = {},
                            const char* platform = "xilinx_u50_gen3x16_xdma_5_202210_1") {
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<project name=\"fpps\"><platform vendor=\"xilinx\" boardid=\"u50\" "
      "name=\"gen3x16\"><device name=\"fpga0\" fpgaDevice=\"virtexuplus:xcu50:fsvh2104:-2:e\"><core "
      "name=\"OCL_REGION_0\" target=\"hw\">\n<kernel name=\"nn_accumulate\" language=\"c\" "
      "vlnv=\"xilinx.com:hls:nn_accumulate:1.0\" preferredWorkGroupSizeMultiple=\"0\" workGroupSize=\"1\" "
      "interrupt=\"true\" hwControlProtocol=\"ap_ctrl_hs\">\n<port name=\"M_AXI_GMEM\" mode=\"master\" "
      "range=\"0xFFFFFFFF\" dataWidth=\"512\" portType=\"addressable\" base=\"0x0\"/>\n<port name=\"S_AXI_CONTROL\" "
      "mode=\"slave\" range=\"0x1000\" dataWidth=\"32\" portType=\"addressable\" base=\"0x0\"/>\n";
  int offset = 0x10;
  std::vector<int> buffers;
  for (int id = 0; id < xrt_args::count; ++id) {
    const xrt_args::KernelArg& a = xrt_args::kArgs[id];
    const bool buffer = a.buffer || (shape.value_arguments_as_buffers && a.bytes == 16);
    const std::size_t size = buffer ? 8 : a.bytes;
    char line[512];
    std::snprintf(line, sizeof line,
                  "<arg name=\"%s\" addressQualifier=\"%d\" id=\"%d\" port=\"%s\" size=\"0x%zx\" offset=\"0x%x\" "
                  "hostOffset=\"0x0\" hostSize=\"0x%zx\" type=\"%s\"/>\n",
                  a.name, buffer ? 1 : 0, id, buffer ? "M_AXI_GMEM" : "S_AXI_CONTROL", size, offset, size,
                  buffer ? "void*" : (size == 16 ? "float4" : "uint"));
    xml += line;
    if (buffer) buffers.push_back(id);
    offset += size <= 8 ? 0xc : 0x14;
  }
  const int units = shape.compute_units;
  for (int c = 0; c < units; ++c) {
    char line[256];
    std::snprintf(line, sizeof line,
                  "<instance name=\"nn_accumulate_%d\"><addrRemap base=\"0x%x\" range=\"0x10000\" "
                  "port=\"S_AXI_CONTROL\"/></instance>\n",
                  c + 1, 0x1800000 + 0x10000 * c);
    xml += line;
  }
  xml += "</kernel></core></device></platform></project>\n";

  // Sections with a count and a variable number of entries.
  const auto table = [](std::int32_t n, std::size_t entry) {
    std::vector<char> t(8 + std::size_t(n) * entry, 0);  // entries start 8 bytes in (alignment)
    std::memcpy(t.data(), &n, sizeof n);
    return t;
  };
  const int banks = 8 * units;
  std::vector<char> topology = table(banks, sizeof(mem_data));
  for (int b = 0; b < banks; ++b) {
    auto* m = reinterpret_cast<mem_data*>(topology.data() + 8) + b;
    m->m_type = MEM_DRAM;
    m->m_used = 1;
    m->m_size = 256 * 1024;  // KiB: a 256 MiB HBM pseudo-channel
    m->m_base_address = std::uint64_t(b) << 28;
    std::snprintf(reinterpret_cast<char*>(m->m_tag), sizeof m->m_tag, "HBM[%d]", b);
  }
  std::vector<char> layout = table(units, sizeof(ip_data));
  for (int c = 0; c < units; ++c) {
    auto* ip = reinterpret_cast<ip_data*>(layout.data() + 8) + c;
    ip->m_type = IP_KERNEL;
    ip->m_base_address = 0x1800000 + 0x10000 * std::uint64_t(c);
    std::snprintf(reinterpret_cast<char*>(ip->m_name), sizeof ip->m_name, "nn_accumulate:nn_accumulate_%d", c + 1);
  }
  std::vector<char> links(sizeof(std::int32_t) + std::size_t(units) * buffers.size() * sizeof(connection), 0);
  auto* conn = reinterpret_cast<connectivity*>(links.data());
  conn->m_count = std::int32_t(std::size_t(units) * buffers.size());
  for (int c = 0; c < units; ++c)
    for (std::size_t i = 0; i < buffers.size(); ++i)
      conn->m_connection[std::size_t(c) * buffers.size() + i] = {buffers[i], c,
                                                                 8 * c + int(std::min<std::size_t>(i, 7))};

  struct Section {
    axlf_section_kind kind;
    const char* name;
    std::vector<char> bytes;
  };
  const auto raw = [](const void* p, std::size_t n) {
    return std::vector<char>(static_cast<const char*>(p), static_cast<const char*>(p) + n);
  };
  const std::vector<Section> sections = {{MEM_TOPOLOGY, "mem_topology", topology},
                                         {IP_LAYOUT, "ip_layout", layout},
                                         {CONNECTIVITY, "connectivity", links},
                                         {EMBEDDED_METADATA, "metadata", raw(xml.data(), xml.size())}};
  std::vector<char> out(sizeof(axlf) + (sections.size() - 1) * sizeof(axlf_section_header), 0);
  auto header = [&] { return reinterpret_cast<axlf*>(out.data()); };
  std::memcpy(header()->m_magic, "xclbin2", 8);
  header()->m_signature_length = -1;
  std::memset(header()->m_keyBlock, 0xff, sizeof header()->m_keyBlock);
  header()->m_header.m_versionMajor = 2;
  header()->m_header.m_versionMinor = 13;
  header()->m_header.m_mode = XCLBIN_FLAT;
  header()->m_header.m_numSections = std::uint32_t(sections.size());
  for (int i = 0; i < 16; ++i) header()->m_header.uuid[i] = static_cast<unsigned char>(0xf0 + i);
  std::strcpy(reinterpret_cast<char*>(header()->m_header.m_platformVBNV), platform);
  for (std::size_t i = 0; i < sections.size(); ++i) {
    while (out.size() % 8) out.push_back(0);
    axlf_section_header& h = header()->m_sections[i];
    h.m_sectionKind = sections[i].kind;
    std::strncpy(h.m_sectionName, sections[i].name, sizeof h.m_sectionName - 1);
    h.m_sectionOffset = out.size();
    h.m_sectionSize = sections[i].bytes.size();
    out.insert(out.end(), sections[i].bytes.begin(), sections[i].bytes.end());
  }
  header()->m_header.m_length = out.size();
  std::ofstream(path, std::ios::binary).write(out.data(), std::streamsize(out.size()));
}

}  // namespace fpps::test
