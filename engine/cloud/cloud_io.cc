#include "engine/cloud/cloud_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/cloud/pcd_header.h"
#include "engine/common/ply_header.h"

namespace binpick {
namespace {

const char* FormatName(CloudFileFormat format) { return format == CloudFileFormat::kPly ? "PLY" : "PCD"; }

// A temporary file removed when it goes out of scope (PCL's readers take file names only).
class TempFile {
 public:
  explicit TempFile(const char* suffix) {
    const char* dir = std::getenv("TMPDIR");
    path_ = absl::StrCat(dir != nullptr && *dir != '\0' ? dir : "/tmp", "/binpick_cloud_XXXXXX", suffix);
    fd_ = mkstemps(path_.data(), static_cast<int>(std::strlen(suffix)));
  }
  ~TempFile() {
    if (fd_ >= 0) {
      close(fd_);
      unlink(path_.c_str());
    }
  }
  bool Write(const std::string& data) {
    if (fd_ < 0) return false;
    size_t written = 0;
    while (written < data.size()) {
      const ssize_t n = write(fd_, data.data() + written, data.size() - written);
      if (n <= 0) return false;
      written += static_cast<size_t>(n);
    }
    return true;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

// Reads field `index` of point `i` as a double, whatever its PCL datatype.
double ReadField(const pcl::PCLPointCloud2& cloud, const pcl::PCLPointField& field, size_t i) {
  const uint8_t* p = cloud.data.data() + i * cloud.point_step + field.offset;
  switch (field.datatype) {
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    case pcl::PCLPointField::INT8: { int8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::UINT8: { uint8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::INT16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::UINT16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::INT32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::UINT32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    default: return std::numeric_limits<double>::quiet_NaN();
  }
}

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& cloud, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    for (const auto& field : cloud.fields) {
      if (field.name == name && field.count >= 1) return &field;
    }
  }
  return nullptr;
}

bool FieldFits(const pcl::PCLPointCloud2& cloud, const pcl::PCLPointField& field) {
  return pcl::getFieldSize(field.datatype) > 0 &&
         field.offset + pcl::getFieldSize(field.datatype) <= cloud.point_step;
}

// a * b, saturating at INT64_MAX (a, b >= 0).
int64_t SaturatingMul(int64_t a, int64_t b) {
  if (b != 0 && a > std::numeric_limits<int64_t>::max() / b) return std::numeric_limits<int64_t>::max();
  return a * b;
}

// PCL's PLYReader resizes its point buffer to the declared vertex count before it reads the body, so the header's
// counts are checked first: the vertices against max_points, their bytes in memory against max_bytes, and all
// declared records against the body they must fit in.
absl::Status CheckPlyDeclaredSize(absl::string_view head, int64_t file_bytes, const CloudLoadLimits& limits,
                                  const std::string& what) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(head);
  if (!header.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is not a readable PLY point cloud: ",
                                                   header.status().message()));
  }
  const PlyElement* vertex = FindPlyElement(*header, "vertex");
  int64_t points = 0, point_bytes = 0;
  if (vertex != nullptr) {
    points = vertex->count;
    for (const PlyProperty& property : vertex->properties) {
      // PCL's PLYReader stores a vertex list as a field of fixed length and asserts (aborts the process) on a
      // list entry it has no room for; a point cloud's vertices have no lists.
      if (property.list_count_bytes > 0) {
        return absl::InvalidArgumentError(absl::StrCat(what, " has a list property '", property.name,
                                                       "' in its vertex element; a PLY point cloud's vertices hold "
                                                       "scalars only"));
      }
      point_bytes += property.value_bytes;
    }
  }
  if (points > limits.max_points || SaturatingMul(points, point_bytes) > limits.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(what, " declares ", points, " points (", point_bytes,
                                                     " bytes each), more than the limit of ", limits.max_points,
                                                     " points or ", limits.max_bytes, " bytes"));
  }
  const int64_t body_bytes = file_bytes - static_cast<int64_t>(header->header_bytes);
  if (MinimumPlyBodyBytes(*header) > body_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is truncated: its header declares more records than its ",
                                                   body_bytes, " bytes of data can hold"));
  }
  return absl::OkStatus();
}

// PCL's PCDReader dereferences missing header fields and allocates WIDTH x HEIGHT (or POINTS) x the point size, or
// a binary_compressed file's stated uncompressed size, before it reads the body; it reads a compressed block of
// the stated size from the mapped file. So all of them are checked against the limits and the body first.
absl::Status CheckPcdDeclaredSize(absl::string_view head, int64_t file_bytes, const CloudLoadLimits& limits,
                                  const std::string& what) {
  absl::StatusOr<PcdHeader> header = ReadPcdHeader(head, what);
  if (!header.ok()) return header.status();
  const int64_t points = std::max(SaturatingMul(header->width, header->height), header->points);
  const int64_t blob_bytes = SaturatingMul(points, header->point_bytes);
  if (points > limits.max_points || blob_bytes > limits.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(what, " declares ", points, " points (", header->point_bytes,
                                                     " bytes each), more than the limit of ", limits.max_points,
                                                     " points or ", limits.max_bytes, " bytes"));
  }
  const int64_t body_bytes = file_bytes - static_cast<int64_t>(header->header_bytes);
  bool fits = true;
  if (header->data == PcdData::kAscii) {
    fits = SaturatingMul(points, header->values) <= body_bytes;  // at least one character a value
  } else if (header->data == PcdData::kBinary) {
    fits = blob_bytes <= body_bytes;
  } else {
    // binary_compressed: uint32 compressed size, uint32 uncompressed size (little-endian), then the LZF block.
    const size_t at = header->header_bytes;
    uint32_t sizes[2] = {0, 0};
    if (at + 8 <= head.size()) std::memcpy(sizes, head.data() + at, 8);
    fits = at + 8 <= head.size() && int64_t{sizes[0]} <= body_bytes - 8 && int64_t{sizes[1]} == blob_bytes;
  }
  if (!fits) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is truncated or corrupt: its header declares ", points,
                                                   " points, which its ", body_bytes, " bytes of data cannot hold"));
  }
  return absl::OkStatus();
}

absl::StatusOr<LoadedCloud> LoadFromPath(const std::string& path, CloudFileFormat format, double metres_per_unit,
                                         const CloudLoadLimits& limits, const std::string& what) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const auto file_bytes = static_cast<int64_t>(in.tellg());
  in.seekg(0);
  std::string head(64 * 1024, '\0');  // the header and a compressed PCD's sizes; PCL takes the file name
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  if (format == CloudFileFormat::kPly) {
    if (absl::Status status = CheckPlyDeclaredSize(head, file_bytes, limits, what); !status.ok()) return status;
    pcl::PLYReader reader;
    rc = reader.read(path, blob);
  } else {
    if (absl::Status status = CheckPcdDeclaredSize(head, file_bytes, limits, what); !status.ok()) return status;
    pcl::PCDReader reader;
    rc = reader.read(path, blob);
  }
  if (rc < 0) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is not a readable ", FormatName(format),
                                                   " point cloud (PCL reader failed with code ", rc,
                                                   "); check the file format and header"));
  }
  const size_t n = static_cast<size_t>(blob.width) * blob.height;
  if (n == 0 || blob.point_step == 0 || blob.data.size() < n * blob.point_step) {
    return absl::InvalidArgumentError(absl::StrCat(what, " has no points (", FormatName(format), ")"));
  }
  if (static_cast<int64_t>(n) > limits.max_points) {
    return absl::ResourceExhaustedError(
        absl::StrCat(what, " has ", n, " points, more than the limit of ", limits.max_points));
  }
  const pcl::PCLPointField* fx = FindField(blob, {"x"});
  const pcl::PCLPointField* fy = FindField(blob, {"y"});
  const pcl::PCLPointField* fz = FindField(blob, {"z"});
  if (fx == nullptr || fy == nullptr || fz == nullptr || !FieldFits(blob, *fx) || !FieldFits(blob, *fy) ||
      !FieldFits(blob, *fz)) {
    return absl::InvalidArgumentError(absl::StrCat(what, " has no x, y, z point fields"));
  }
  const pcl::PCLPointField* fnx = FindField(blob, {"normal_x", "nx"});
  const pcl::PCLPointField* fny = FindField(blob, {"normal_y", "ny"});
  const pcl::PCLPointField* fnz = FindField(blob, {"normal_z", "nz"});
  const bool has_normals = fnx != nullptr && fny != nullptr && fnz != nullptr && FieldFits(blob, *fnx) &&
                           FieldFits(blob, *fny) && FieldFits(blob, *fnz);

  LoadedCloud out;
  out.file_points = static_cast<int64_t>(n);
  out.file_had_normals = has_normals;
  out.cloud.points.reserve(n);
  if (has_normals) out.cloud.normals.reserve(n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(ReadField(blob, *fx, i), ReadField(blob, *fy, i), ReadField(blob, *fz, i));
    if (!p.allFinite()) {
      ++out.dropped_non_finite;
      continue;
    }
    out.cloud.points.push_back((p * metres_per_unit).cast<float>());
    if (has_normals) {
      const Eigen::Vector3d normal(ReadField(blob, *fnx, i), ReadField(blob, *fny, i), ReadField(blob, *fnz, i));
      const double length = normal.norm();
      if (std::isfinite(length) && length > 1e-12) {
        out.cloud.normals.push_back((normal / length).cast<float>());
      } else {
        ++out.dropped_bad_normals;
        out.cloud.normals.emplace_back(nan, nan, nan);
      }
    }
  }
  if (out.cloud.points.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(what, " has ", n, " points but none with finite coordinates"));
  }
  return out;
}

absl::Status CheckScale(double metres_per_unit) {
  if (!std::isfinite(metres_per_unit) || metres_per_unit <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("cloud unit scale ", metres_per_unit,
                                                   " m per unit must be positive and finite (1e-3 for mm, 1 for m)"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<LoadedCloud> LoadCloud(const std::string& data, CloudFileFormat format, double metres_per_unit,
                                      const CloudLoadLimits& limits) {
  if (absl::Status status = CheckScale(metres_per_unit); !status.ok()) return status;
  if (data.empty()) return absl::InvalidArgumentError(absl::StrCat("the ", FormatName(format), " cloud is empty"));
  if (static_cast<int64_t>(data.size()) > limits.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat("the cloud has ", data.size(), " bytes, more than the limit of ",
                                                     limits.max_bytes));
  }
  // Cheap magic check first: PCL's readers print noise and can be slow on garbage.
  const std::string magic = format == CloudFileFormat::kPly ? "ply" : "";
  if (!magic.empty() && data.compare(0, magic.size(), magic) != 0) {
    return absl::InvalidArgumentError("the PLY cloud does not start with \"ply\"; it is not a PLY file");
  }
  TempFile file(format == CloudFileFormat::kPly ? ".ply" : ".pcd");
  if (!file.Write(data)) {
    return absl::InternalError(absl::StrCat("could not write a temporary file for the cloud: ", std::strerror(errno)));
  }
  return LoadFromPath(file.path(), format, metres_per_unit, limits,
                      absl::StrCat("the ", FormatName(format), " cloud"));
}

absl::StatusOr<LoadedCloud> LoadCloudFile(const std::string& path, double metres_per_unit,
                                          const CloudLoadLimits& limits) {
  if (absl::Status status = CheckScale(metres_per_unit); !status.ok()) return status;
  std::string extension = path.substr(path.find_last_of('.') == std::string::npos ? path.size()
                                                                                   : path.find_last_of('.') + 1);
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  CloudFileFormat format;
  if (extension == "ply") {
    format = CloudFileFormat::kPly;
  } else if (extension == "pcd") {
    format = CloudFileFormat::kPcd;
  } else {
    return absl::InvalidArgumentError(absl::StrCat("cloud file ", path, " has extension \"", extension,
                                                   "\"; use .ply or .pcd"));
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open cloud file ", path));
  const auto size = static_cast<int64_t>(in.tellg());
  if (size <= 0) return absl::InvalidArgumentError(absl::StrCat("cloud file ", path, " is empty"));
  if (size > limits.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat("cloud file ", path, " has ", size,
                                                     " bytes, more than the limit of ", limits.max_bytes));
  }
  if (format == CloudFileFormat::kPly) {
    char head[3] = {0, 0, 0};
    in.seekg(0);
    in.read(head, 3);
    if (std::string(head, 3) != "ply") {
      return absl::InvalidArgumentError(absl::StrCat("cloud file ", path, " does not start with \"ply\""));
    }
  }
  in.close();
  return LoadFromPath(path, format, metres_per_unit, limits, absl::StrCat("cloud file ", path));
}

}  // namespace binpick
