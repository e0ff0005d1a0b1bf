// Text shared by every layer's messages, and whole text files read as bytes.
#pragma once

#include <string>
#include <vector>

namespace armsim {

// "a, b, c" (empty for no names): the "known: ..." list of an error about an unknown name.
std::string join_names(const std::vector<std::string>& names);
// `text` with every occurrence of `from` (not empty) replaced by `to`.
std::string replace_all(std::string text, const std::string& from, const std::string& to);
// The whole file as bytes; InputError "PATH: cannot read (REASON)" when it cannot be read.
std::string read_whole_file(const std::string& path);

}  // namespace armsim
