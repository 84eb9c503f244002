#pragma once
// An assimp IOSystem that serves exactly one file, the uploaded mesh bytes, and refuses every other path: an OBJ's
// mtllib, a glTF buffer or image uri, an absolute path, a relative path climbing out. assimp's own
// ReadFileFromMemory passes such paths on to the real file system, so an upload could make the server read its own
// files into a mesh. Engine-internal (mesh_import.cc and its tests); it includes assimp headers.
// Not thread-safe: one instance per import, owned by the Assimp::Importer it is given to.

#include <string>
#include <string_view>
#include <vector>

#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>

namespace binpick {

class UploadOnlyIOSystem : public Assimp::IOSystem {
 public:
  // Serves `bytes` (not copied: they must outlive every stream opened) under the file name `name`, e.g.
  // "upload.obj" (the extension tells assimp the format).
  UploadOnlyIOSystem(std::string_view bytes, std::string name);

  // True for `name` only.
  bool Exists(const char* path) const override;
  char getOsSeparator() const override { return '/'; }
  // A read-only stream over the bytes for `name` opened for reading; nullptr (and the path recorded) otherwise.
  Assimp::IOStream* Open(const char* path, const char* mode = "rb") override;
  void Close(Assimp::IOStream* stream) override;

  const std::string& name() const { return name_; }
  // Every other path assimp asked for (Exists or Open), in order: what the upload tried to reach.
  const std::vector<std::string>& refused_paths() const { return refused_paths_; }

 private:
  std::string_view bytes_;
  std::string name_;
  mutable std::vector<std::string> refused_paths_;
};

}  // namespace binpick
