#pragma once
// Writes a minimal xclbin2 container describing fpps's nn_accumulate kernel
// (memory topology, IP layout, connectivity, kernel metadata) with no
// bitstream: enough for XRT's noop shim to load it and run the host code
// end to end. Debian's xclbinutil is a broken wrapper, so tests make their own.
#include <xclbin.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace fpps::test {

inline void writeNoopXclbin(const std::string& path, const char* platform = "xilinx_u50_gen3x16_xdma_5_202210_1") {
  // nn_accumulate's arguments, in order: name, is a pointer, bytes.
  struct Arg {
    const char* name;
    bool global;
    int size;
  };
  const Arg args[] = {{"source", true, 8},     {"n_source", false, 4}, {"tx", true, 8},       {"ty", true, 8},
                      {"tz", true, 8},         {"n_blocks", false, 4}, {"r0", false, 16},     {"r1", false, 16},
                      {"r2", false, 16},       {"origin", false, 16},  {"scales", false, 16}, {"partials", true, 8},
                      {"best_index", true, 8}, {"best_dist", true, 8}};
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<project name=\"fpps\"><platform vendor=\"xilinx\" boardid=\"u50\" "
      "name=\"gen3x16\"><device name=\"fpga0\" fpgaDevice=\"virtexuplus:xcu50:fsvh2104:-2:e\"><core "
      "name=\"OCL_REGION_0\" target=\"hw\">\n<kernel name=\"nn_accumulate\" language=\"c\" "
      "vlnv=\"xilinx.com:hls:nn_accumulate:1.0\" preferredWorkGroupSizeMultiple=\"0\" workGroupSize=\"1\" "
      "interrupt=\"true\" hwControlProtocol=\"ap_ctrl_hs\">\n<port name=\"M_AXI_GMEM\" mode=\"master\" "
      "range=\"0xFFFFFFFF\" dataWidth=\"512\" portType=\"addressable\" base=\"0x0\"/>\n<port name=\"S_AXI_CONTROL\" "
      "mode=\"slave\" range=\"0x1000\" dataWidth=\"32\" portType=\"addressable\" base=\"0x0\"/>\n";
  int offset = 0x10, id = 0;
  std::vector<int> globals;
  for (const Arg& a : args) {
    char line[512];
    std::snprintf(line, sizeof line,
                  "<arg name=\"%s\" addressQualifier=\"%d\" id=\"%d\" port=\"%s\" size=\"0x%x\" offset=\"0x%x\" "
                  "hostOffset=\"0x0\" hostSize=\"0x%x\" type=\"%s\"/>\n",
                  a.name, a.global ? 1 : 0, id, a.global ? "M_AXI_GMEM" : "S_AXI_CONTROL", a.size, offset, a.size,
                  a.global ? "void*" : (a.size == 16 ? "float4" : "uint"));
    xml += line;
    if (a.global) globals.push_back(id);
    offset += a.size <= 8 ? 0xc : 0x14;
    ++id;
  }
  xml +=
      "<instance name=\"nn_accumulate_1\"><addrRemap base=\"0x1800000\" range=\"0x10000\" "
      "port=\"S_AXI_CONTROL\"/></instance>\n</kernel></core></device></platform></project>\n";

  mem_topology topology{};
  topology.m_count = 1;
  topology.m_mem_data[0].m_type = MEM_DRAM;
  topology.m_mem_data[0].m_used = 1;
  topology.m_mem_data[0].m_size = 256 * 1024;  // KiB: one 256 MiB HBM pseudo-channel
  std::strcpy(reinterpret_cast<char*>(topology.m_mem_data[0].m_tag), "HBM[0]");
  ip_layout layout{};
  layout.m_count = 1;
  layout.m_ip_data[0].m_type = IP_KERNEL;
  layout.m_ip_data[0].m_base_address = 0x1800000;
  std::strcpy(reinterpret_cast<char*>(layout.m_ip_data[0].m_name), "nn_accumulate:nn_accumulate_1");
  std::vector<char> links(sizeof(std::int32_t) + globals.size() * sizeof(connection), 0);
  auto* conn = reinterpret_cast<connectivity*>(links.data());
  conn->m_count = std::int32_t(globals.size());
  for (std::size_t i = 0; i < globals.size(); ++i) conn->m_connection[i] = {globals[i], 0, 0};

  struct Section {
    axlf_section_kind kind;
    const char* name;
    std::vector<char> bytes;
  };
  const auto raw = [](const void* p, std::size_t n) {
    return std::vector<char>(static_cast<const char*>(p), static_cast<const char*>(p) + n);
  };
  const std::vector<Section> sections = {{MEM_TOPOLOGY, "mem_topology", raw(&topology, sizeof topology)},
                                         {IP_LAYOUT, "ip_layout", raw(&layout, sizeof layout)},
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
