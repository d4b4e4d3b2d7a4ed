#pragma once
// Plot pieces for the SVGs fpps writes (eval --plot, bench --plot): axes
// with ticks at round numbers, three significant digits, a legend, bars.
// Elements carry a class (axis, tick, trajectory, bar, legend) so that a
// test, or a reader's script, can find them.
#include <string>
#include <utility>
#include <vector>

namespace fpps::svg {

// Ticks at multiples of a round step (1, 2 or 5 times a power of ten)
// within [lo, hi].
struct Ticks {
  double step = 1;
  std::vector<double> values;
};
Ticks roundTicks(double lo, double hi, int at_most = 7);
// Ticks at the powers of ten within [lo, hi] (lo > 0), for a log axis.
Ticks decadeTicks(double lo, double hi);

// v with three significant digits and no exponent for everyday sizes.
std::string number(double v);
// Text made safe inside an element or an attribute.
std::string escape(const std::string& text);
// The k-th series colour (ground truth is drawn in black by its caller).
const char* seriesColour(int k);

std::string document(double width, double height, const std::string& body);
std::string text(double x, double y, const std::string& s, const std::string& attributes = "");

// A rectangle of the page showing [x0, x1] x [y0, y1] of the data (y up).
class Panel {
 public:
  Panel(double left, double top, double width, double height, double x0, double x1, double y0, double y1,
        bool log_x = false);
  double px(double x) const;
  double py(double y) const;
  // The frame, a tick with its label at each value, a grid line through the
  // plot, and the axis titles.
  std::string axes(const Ticks& x, const Ticks& y, const std::string& x_title, const std::string& y_title) const;
  std::string polyline(const std::vector<std::pair<double, double>>& points, const char* colour,
                       const std::string& name, double stroke_width = 2) const;
  // Entries top to bottom in the panel's upper left corner.
  std::string legend(const std::vector<std::pair<std::string, const char*>>& entries) const;
  double left() const { return left_; }
  double top() const { return top_; }
  double width() const { return width_; }
  double height() const { return height_; }

 private:
  double left_, top_, width_, height_, x0_, x1_, y0_, y1_;
  bool log_x_;
};

struct Bar {
  std::string group, label;  // e.g. the sequence and the engine
  double value, low, high;   // the bar's length and a whisker from low to high
  int colour = 0;            // seriesColour's index: one per engine, the same in every group
};
// Horizontal bars on a log axis (latencies of engines an order of magnitude
// apart stay readable), one row per bar, each labelled with its value.
std::string barChart(const std::string& title, const std::string& value_title, const std::vector<Bar>& bars);

}  // namespace fpps::svg
