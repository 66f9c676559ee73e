// Words in messages: the nearest known word to a misspelt one, and lists of choices.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace shadelab {

// " (did you mean 'x'?)" when a known word is close to `word` (an edit distance of at most
// about a third of its length), else "".
std::string suggestion(const std::string& word, const std::vector<std::string>& known);
// "'a', 'b' or 'c'".
std::string join_quoted(const std::vector<std::string>& words);
// The longest start of `text` of at most `bytes` bytes that does not split a UTF-8 character,
// for quoting the start of a line.
std::string_view utf8_prefix(std::string_view text, std::size_t bytes);

}  // namespace shadelab
