#include "evaluation/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace fpps::svg {

Ticks roundTicks(double lo, double hi, int at_most) {
  Ticks t;
  const double span = std::max(hi - lo, 1e-12);
  const double magnitude = std::pow(10.0, std::floor(std::log10(span)));
  for (double m : {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0}) {
    t.step = m * magnitude;
    if (span / t.step <= at_most) break;
  }
  for (double v = std::ceil(lo / t.step - 1e-9) * t.step; v <= hi + 1e-9 * t.step; v += t.step)
    t.values.push_back(std::abs(v) < 1e-9 * t.step ? 0.0 : v);
  return t;
}

Ticks decadeTicks(double lo, double hi) {
  Ticks t;
  t.step = 10;
  for (double e = std::ceil(std::log10(lo) - 1e-9); e <= std::log10(hi) + 1e-9; e += 1)
    t.values.push_back(std::pow(10.0, e));
  return t;
}

std::string number(double v) {
  if (v == 0 || !std::isfinite(v)) return v == 0 ? "0" : "n/a";
  const int digits = int(std::floor(std::log10(std::abs(v))));
  std::ostringstream s;
  if (digits >= 6 || digits < -4) {
    s << std::setprecision(3) << v;
    return s.str();
  }
  s << std::fixed << std::setprecision(std::max(0, 2 - digits)) << v;
  std::string out = s.str();
  if (out.find('.') != std::string::npos) {  // 2.50 -> 2.5, 3.00 -> 3
    out.erase(out.find_last_not_of('0') + 1);
    if (out.back() == '.') out.pop_back();
  }
  return out;
}

std::string escape(const std::string& in) {
  std::string out;
  for (char c : in) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '\'')
      out += "&apos;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

const char* seriesColour(int k) {
  static const char* colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2"};
  return colours[k % 7];
}

std::string document(double width, double height, const std::string& body) {
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height << "' viewBox='0 0 "
    << width << " " << height << "' font-family='sans-serif' font-size='12'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n"
    << body << "</svg>\n";
  return s.str();
}

std::string text(double x, double y, const std::string& s, const std::string& attributes) {
  std::ostringstream o;
  o << "<text x='" << x << "' y='" << y << "'" << (attributes.empty() ? "" : " " + attributes) << ">" << escape(s)
    << "</text>\n";
  return o.str();
}

Panel::Panel(double left, double top, double width, double height, double x0, double x1, double y0, double y1,
             bool log_x)
    : left_(left), top_(top), width_(width), height_(height), x0_(x0), x1_(x1), y0_(y0), y1_(y1), log_x_(log_x) {
  if (log_x_) x0_ = std::log10(x0_), x1_ = std::log10(x1_);
  if (x1_ <= x0_) x1_ = x0_ + 1;
  if (y1_ <= y0_) y1_ = y0_ + 1;
}

double Panel::px(double x) const {
  return left_ + ((log_x_ ? std::log10(x) : x) - x0_) / (x1_ - x0_) * width_;
}
double Panel::py(double y) const {
  return top_ + height_ - (y - y0_) / (y1_ - y0_) * height_;
}

std::string Panel::axes(const Ticks& x, const Ticks& y, const std::string& x_title, const std::string& y_title) const {
  std::ostringstream s;
  const double bottom = top_ + height_, right = left_ + width_;
  for (double v : x.values) {
    const double p = px(v);
    s << "<line class='grid' x1='" << p << "' y1='" << top_ << "' x2='" << p << "' y2='" << bottom
      << "' stroke='#eee'/>\n<line class='tick x' x1='" << p << "' y1='" << bottom << "' x2='" << p << "' y2='"
      << bottom + 5 << "' stroke='#444'/>\n"
      << text(p, bottom + 18, number(v), "class='tick-label x' text-anchor='middle'");
  }
  for (double v : y.values) {
    const double p = py(v);
    s << "<line class='grid' x1='" << left_ << "' y1='" << p << "' x2='" << right << "' y2='" << p
      << "' stroke='#eee'/>\n<line class='tick y' x1='" << left_ - 5 << "' y1='" << p << "' x2='" << left_ << "' y2='"
      << p << "' stroke='#444'/>\n"
      << text(left_ - 8, p + 4, number(v), "class='tick-label y' text-anchor='end'");
  }
  s << "<rect class='axis' x='" << left_ << "' y='" << top_ << "' width='" << width_ << "' height='" << height_
    << "' fill='none' stroke='#444'/>\n"
    << text(left_ + width_ / 2, bottom + 36, x_title, "class='axis-title x' text-anchor='middle'");
  if (!y_title.empty()) {
    const double cx = left_ - 52, cy = top_ + height_ / 2;
    std::ostringstream rotate;
    rotate << "class='axis-title y' text-anchor='middle' transform='rotate(-90 " << cx << " " << cy << ")'";
    s << text(cx, cy, y_title, rotate.str());
  }
  return s.str();
}

std::string Panel::polyline(const std::vector<std::pair<double, double>>& points, const char* colour,
                            const std::string& name, double stroke_width) const {
  std::ostringstream s;
  s << "<polyline class='trajectory' data-name='" << escape(name) << "' fill='none' stroke='" << colour
    << "' stroke-width='" << stroke_width << "' stroke-linejoin='round' points='";
  for (const auto& [x, y] : points) s << px(x) << "," << py(y) << " ";
  s << "'/>\n";
  return s.str();
}

std::string Panel::legend(const std::vector<std::pair<std::string, const char*>>& entries) const {
  std::ostringstream s;
  s << "<g class='legend'>\n";
  double y = top_ + 16;
  for (const auto& [name, colour] : entries) {
    s << "<line x1='" << left_ + 10 << "' y1='" << y - 4 << "' x2='" << left_ + 32 << "' y2='" << y - 4 << "' stroke='"
      << colour << "' stroke-width='3'/>\n"
      << text(left_ + 38, y, name, "class='legend-entry'");
    y += 16;
  }
  s << "</g>\n";
  return s.str();
}

std::string barChart(const std::string& title, const std::string& value_title, const std::vector<Bar>& bars) {
  double lo = 1e300, hi = -1e300;
  for (const Bar& b : bars)
    for (double v : {b.value, b.low, b.high})
      if (v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
  if (lo > hi) lo = 1, hi = 10;
  lo = std::pow(10.0, std::floor(std::log10(lo))), hi = std::pow(10.0, std::ceil(std::log10(hi) + 1e-9));
  const double row = 24, label_width = 260, plot_width = 420;
  std::vector<std::string> groups;
  for (const Bar& b : bars)
    if (groups.empty() || groups.back() != b.group) groups.push_back(b.group);
  const double height = row * double(bars.size() + groups.size());
  const Panel panel(label_width, 50, plot_width, std::max(height, row), lo, hi, 0, 1, true);
  std::ostringstream s;
  s << text(10, 26, title, "font-size='15'") << panel.axes(decadeTicks(lo, hi), {}, value_title + " (log scale)", "");
  double y = panel.top();
  std::string group;
  for (const Bar& b : bars) {
    if (b.group != group) {
      group = b.group;
      s << text(10, y + row * 0.7, group, "class='group' font-weight='bold'");
      y += row;
    }
    const double x0 = panel.px(lo), x1 = panel.px(std::max(b.value, lo)), mid = y + row / 2;
    s << "<rect class='bar' data-name='" << escape(b.label) << "' data-value='" << b.value << "' x='" << x0 << "' y='"
      << y + 4 << "' width='" << x1 - x0 << "' height='" << row - 8 << "' fill='" << seriesColour(b.colour)
      << "' fill-opacity='0.8'/>\n";
    if (b.high > b.low && b.low > 0)
      s << "<line class='whisker' x1='" << panel.px(b.low) << "' y1='" << mid << "' x2='" << panel.px(b.high)
        << "' y2='" << mid << "' stroke='#222'/>\n";
    s << text(label_width - 8, mid + 4, b.label, "class='bar-label' text-anchor='end'")
      << text(std::max(x1, b.high > 0 ? panel.px(b.high) : x1) + 6, mid + 4, number(b.value), "class='bar-value'");
    y += row;
  }
  return document(label_width + plot_width + 80, panel.top() + panel.height() + 60, s.str());
}

}  // namespace fpps::svg
