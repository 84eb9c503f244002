#include "engine/common/file_contents.h"

#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace binpick {

absl::StatusOr<std::string> ReadFileContents(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  std::ostringstream data;
  data << file.rdbuf();
  if (file.bad()) return absl::DataLossError(absl::StrCat("read of ", path, " failed"));
  return data.str();
}

}  // namespace binpick
