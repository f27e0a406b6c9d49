// How every message names a segment and a time. A segment by its place in the timeline's `segments`
// list, counted from 1, as the add-on's list and strips number them ("segment 1" is the first); data
// stays 0-based: the report's `index`, the per-frame `segment` and Python's `regenerate=[…]` are
// positions in the list. Seconds with up to 6 significant digits and always a decimal point.
//
//   ft::segment_label(seg.index);   // "segment 3" for the third segment of the JSON
//   ft::seconds_label(13.0);        // "13.0" (not std::to_string's "13.000000")
#pragma once

#include <sstream>
#include <string>

namespace ft {

inline std::string segment_label(int position) { return "segment " + std::to_string(position + 1); }

inline std::string seconds_label(double seconds) {
  std::ostringstream out;
  out.precision(6);
  out << seconds;
  std::string text = out.str();
  if (text.find_first_of(".en") == std::string::npos) text += ".0";  // n: nan, inf
  return text;
}

}  // namespace ft
