// report.html: one self-contained page per comparison that a reader opens in a browser. The
// table, every figure (PNG, embedded as data: URIs) and the video if one was rendered (MP4,
// embedded too), so that the file can be mailed or attached alone; links to the runs' files and
// the figures' SVG and PDF resolve beside it.
#pragma once

#include <string>
#include <vector>

#include <armsim/report/comparison.h>

namespace armsim {

struct ReportContent {
  ComparisonTable table;
  std::vector<std::string> runs;     // run directories, relative to the report's folder
  std::vector<std::string> figures;  // PNG files, relative to the report's folder, in order
  std::string video;                 // an MP4 relative to the report's folder; empty: none
};

// The page's HTML; reads the figure and video files from `dir` (InputError naming a missing one).
std::string report_html(const std::string& dir, const ReportContent& content);
// Writes DIR/report.html (write_file: never half a file).
void write_report_html(const std::string& dir, const ReportContent& content);

// RFC 4648 base64 (OpenSSL's encoder) of `bytes`.
std::string base64(const std::string& bytes);

}  // namespace armsim
