#pragma once
// The file and text chores of the tests: reading a shipped file, editing a document, a scratch folder.
// Tests only (they report through gtest).
#include <filesystem>
#include <string>
#include <vector>

namespace toro::testing {

/// The whole text of `path` (empty when it cannot be read: the test's own checks then fail on it).
std::string readText(const std::filesystem::path& path);

/// The lines of `path`, without their line ends.
std::vector<std::string> readLines(const std::filesystem::path& path);

/// `text` with its first occurrence of `from` replaced by `to`. A `from` that is not in `text` is a test
/// failure (the edit the test meant to make was not made), and `text` comes back unchanged.
std::string replacedOnce(std::string text, const std::string& from, const std::string& to);

/// 1-based number of the first line of `text` containing `needle`, -1 when none does.
int lineOf(const std::string& text, const std::string& needle);

/// A fresh folder under the system temp folder (mkdtemp of `<prefix>_XXXXXX`), removed with its content
/// at the end of the scope.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "toro_test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  /// Writes `text` to the file `name` in the folder; returns its path.
  std::filesystem::path write(const std::string& name, const std::string& text) const;

 private:
  std::filesystem::path path_;
};

}  // namespace toro::testing
