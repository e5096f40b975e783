#pragma once
// Checking what a text or the error a call throws mentions (for tests of "bad input is refused with a
// clear error naming the input and the problem", and of what a process prints).
#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace toro::testing {

/// Expects `text` to contain every one of `fragments` (each one missing is a failure showing `text`).
inline void expectMentions(const std::string& text, const std::vector<std::string>& fragments) {
  for (const auto& f : fragments)
    EXPECT_NE(text.find(f), std::string::npos) << "missing '" << f << "' in: " << text;
}

/// The message of the `Error` thrown by `call()`, empty when it throws none.
template <class Error, class Call>
std::string errorMessageOf(Call&& call) {
  try {
    call();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// Expects `call()` to throw an `Error` whose message contains every one of `fragments`.
template <class Error, class Call>
void expectErrorMentioning(Call&& call, const std::vector<std::string>& fragments) {
  try {
    call();
    ADD_FAILURE() << "no error; expected one mentioning '" << (fragments.empty() ? "" : fragments.front())
                  << "'";
  } catch (const Error& e) {
    expectMentions(e.what(), fragments);
  }
}

}  // namespace toro::testing
