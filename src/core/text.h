// Text shared by every layer's messages, and whole text files read as bytes.
#pragma once

#include <string>
#include <vector>

namespace armsim {

// "a, b, c" (empty for no names): the "known: ..." list of an error about an unknown name.
std::string join_names(const std::vector<std::string>& names);
// " (did you mean 'x'?)" for the candidate nearest to `name` by edit distance (case-insensitive),
// if it is near enough to be a typo (at most a third of the name's letters, at least one);
// otherwise empty. For the messages about an unknown scene, controller, key, ...
std::string did_you_mean(const std::string& name, const std::vector<std::string>& candidates);
// `text` with every occurrence of `from` (not empty) replaced by `to`.
std::string replace_all(std::string text, const std::string& from, const std::string& to);
// Whether `s` ends with `suffix` (a file's extension, say).
bool ends_with(const std::string& s, const std::string& suffix);
// RFC 4180: a field holding a comma, a quote or a line break is quoted, its quotes doubled.
std::string csv_field(const std::string& s);
// The fields of one CSV line written so (quotes undone).
std::vector<std::string> csv_fields(const std::string& line);
// The whole file as bytes; InputError "PATH: cannot read (REASON)" when it cannot be read.
std::string read_whole_file(const std::string& path);

}  // namespace armsim
