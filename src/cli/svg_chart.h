#pragma once
// A small log-log line chart as SVG (for fpps bench --sweep).
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace fpps::cli {

using SeriesPoints = std::vector<std::pair<double, double>>;

inline std::string logLogChart(const std::string& title, const std::string& x_label, const std::string& y_label,
                               const std::map<std::string, SeriesPoints>& series) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& [name, pts] : series)
    for (const auto& [x, y] : pts)
      if (x > 0 && y > 0) {
        x0 = std::min(x0, std::log10(x));
        x1 = std::max(x1, std::log10(x));
        y0 = std::min(y0, std::log10(y));
        y1 = std::max(y1, std::log10(y));
      }
  if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  y0 = std::floor(y0), y1 = std::ceil(y1 + 1e-9), x1 = std::max(x1, x0 + 1e-3);
  const double L = 70, T = 40, W = 520, H = 340;
  auto px = [&](double x) { return L + (std::log10(x) - x0) / (x1 - x0) * W; };
  auto py = [&](double y) { return T + H - (std::log10(y) - y0) / (y1 - y0) * H; };
  static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='700' height='440' font-family='sans-serif' font-size='12'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n<text x='" << L << "' y='24' font-size='15'>" << title
    << "</text>\n<rect x='" << L << "' y='" << T << "' width='" << W << "' height='" << H
    << "' fill='none' stroke='#999'/>\n";
  for (double e = y0; e <= y1 + 1e-9; e += 1)
    s << "<text x='" << L - 8 << "' y='" << T + H - (e - y0) / (y1 - y0) * H + 4 << "' text-anchor='end'>1e" << int(e)
      << "</text>\n";
  s << "<text x='" << L + W / 2 << "' y='" << T + H + 34 << "' text-anchor='middle'>" << x_label
    << " (log)</text>\n<text x='16' y='" << T + H / 2 << "' transform='rotate(-90 16 " << T + H / 2
    << ")' text-anchor='middle'>" << y_label << " (log)</text>\n";
  int k = 0;
  for (const auto& [name, pts] : series) {
    const char* c = colors[k % 6];
    s << "<polyline fill='none' stroke='" << c << "' stroke-width='2' points='";
    for (const auto& [x, y] : pts)
      if (x > 0 && y > 0) s << px(x) << "," << py(y) << " ";
    s << "'/>\n<text x='" << L + W + 8 << "' y='" << T + 16 + 16 * k << "' fill='" << c << "'>" << name << "</text>\n";
    ++k;
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace fpps::cli
