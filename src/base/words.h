// Words in messages: the nearest known word to a misspelt one, and lists of choices.
#pragma once

#include <string>
#include <vector>

namespace shadelab {

// " (did you mean 'x'?)" when a known word is close to `word` (an edit distance of at most
// about a third of its length), else "".
std::string suggestion(const std::string& word, const std::vector<std::string>& known);
// "'a', 'b' or 'c'".
std::string join_quoted(const std::vector<std::string>& words);

}  // namespace shadelab
