#include <armsim/report/html_report.h>

#include <fmt/format.h>
#include <openssl/evp.h>

#include <filesystem>

#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/core/version.h>

namespace armsim {
namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// "fig07_position_errors" -> "fig07 position errors": the image holds the figure's own title.
std::string caption(const std::string& stem) { return replace_all(stem, "_", " "); }

const char* kStyle =
    "body{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;max-width:1400px;margin:1.5em auto;padding:0 1em;"
    "color:#222}\n"
    "table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;padding:.3em .6em}\n"
    "td{text-align:right}td:first-child,th:first-child{text-align:left}th{background:#eee}\n"
    "tbody tr:nth-child(even){background:#f7f7f7}\n"
    "figure{margin:1.5em 0}figure img,video{max-width:100%;height:auto;border:1px solid #ddd}\n"
    "figcaption{color:#555;font-size:.9em}code{background:#f2f2f2;padding:0 .2em}\n";

}  // namespace

std::string base64(const std::string& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<int>(bytes.size()));
  out.resize(static_cast<size_t>(n));
  return out;
}

std::string report_html(const std::string& dir, const ReportContent& c) {
  namespace fs = std::filesystem;
  const ComparisonTable& t = c.table;
  std::string controllers;
  for (size_t i = 1; i < t.header.size() && i <= c.runs.size(); ++i) controllers += (i > 1 ? ", " : "") + t.header[i];
  std::string h = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>armsim compare: {0}</title>\n<style>\n{1}</style>\n</head>\n<body>\n"
      "<h1>{0}: {2}</h1>\n<p>{3}</p>\n<p>Written by <code>armsim compare</code> (armsim {4}). The runs, the figures' SVG "
      "and PDF files and <code>comparison.json</code> stand beside this file.</p>\n",
      escape(t.scene), kStyle, escape(controllers), escape(t.description), escape(version()));
  h += "<h2>Performance factors</h2>\n<table>\n<thead><tr>";
  for (const std::string& cell : t.header) h += "<th>" + escape(cell) + "</th>";
  h += "</tr></thead>\n<tbody>\n";
  for (const std::vector<std::string>& row : t.rows) {
    h += "<tr>";
    for (const std::string& cell : row) h += "<td>" + escape(cell) + "</td>";
    h += "</tr>\n";
  }
  h += "</tbody>\n</table>\n";
  for (const std::string& note : t.notes) h += "<p>" + escape(note) + "</p>\n";
  if (!c.video.empty()) {
    h += "<h2>Video</h2>\n";
    h += fmt::format("<video controls muted loop playsinline preload=\"auto\" src=\"data:video/mp4;base64,{}\"></video>\n",
                     base64(read_whole_file((fs::path(dir) / c.video).string())));
    h += fmt::format("<p>Also as <a href=\"{0}\">{0}</a>.</p>\n", escape(c.video));
  }
  if (!c.figures.empty()) h += "<h2>Figures</h2>\n";
  for (const std::string& png : c.figures) {
    const fs::path p(png);
    const std::string stem = p.stem().string();
    const std::string svg = (p.parent_path() / (stem + ".svg")).string(), pdf = (p.parent_path() / (stem + ".pdf")).string();
    h += fmt::format(
        "<figure id=\"{0}\">\n<img alt=\"{1}\" src=\"data:image/png;base64,{2}\">\n"
        "<figcaption>{1}: <a href=\"{3}\">SVG</a>, <a href=\"{4}\">PDF</a></figcaption>\n</figure>\n",
        escape(stem), escape(caption(stem)), base64(read_whole_file((fs::path(dir) / png).string())), escape(svg),
        escape(pdf));
  }
  h += "<h2>Runs</h2>\n<ul>\n";
  for (const std::string& r : c.runs)
    h += fmt::format(
        "<li><code>{0}</code>: <a href=\"{0}/summary.json\">summary.json</a>, <a href=\"{0}/timeseries.csv\">timeseries.csv</a> "
        "(<a href=\"{0}/timeseries.columns.csv\">its columns</a>), <a href=\"{0}/timing.csv\">timing.csv</a></li>\n",
        escape(r));
  h += "</ul>\n</body>\n</html>\n";
  return h;
}

void write_report_html(const std::string& dir, const ReportContent& content) {
  write_file(dir + "/report.html", report_html(dir, content));
}

}  // namespace armsim
