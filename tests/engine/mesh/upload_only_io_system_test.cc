#include "engine/mesh/upload_only_io_system.h"

#include <memory>
#include <string>

#include <assimp/Importer.hpp>
#include <assimp/scene.h>

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(UploadOnlyIOSystem, ServesTheUploadReadOnlyAndRefusesEveryOtherPath) {
  const std::string bytes = "0123456789";
  UploadOnlyIOSystem io(bytes, "upload.obj");
  EXPECT_TRUE(io.Exists("upload.obj"));
  EXPECT_FALSE(io.Exists("/etc/passwd"));
  EXPECT_EQ(io.Open("upload.obj", "wb"), nullptr);
  EXPECT_EQ(io.Open("../upload.obj"), nullptr);
  Assimp::IOStream* stream = io.Open("upload.obj");
  ASSERT_NE(stream, nullptr);
  EXPECT_EQ(stream->FileSize(), 10u);
  char buffer[8] = {};
  EXPECT_EQ(stream->Read(buffer, 4, 2), 2u);
  EXPECT_EQ(std::string(buffer, 8), "01234567");
  EXPECT_EQ(stream->Read(buffer, 4, 2), 0u);  // 2 bytes left: no whole 4-byte item
  EXPECT_EQ(stream->Read(buffer, 0, 5), 0u);
  EXPECT_EQ(stream->Seek(3, aiOrigin_END), AI_SUCCESS);
  EXPECT_EQ(stream->Tell(), 7u);
  EXPECT_EQ(stream->Seek(11, aiOrigin_SET), AI_FAILURE);
  io.Close(stream);
  EXPECT_EQ(io.refused_paths(), (std::vector<std::string>{"/etc/passwd", "upload.obj", "../upload.obj"}));
}

// What an OBJ's mtllib asks for reaches the IO system, which refuses it; the geometry imports without it.
TEST(UploadOnlyIOSystem, RefusesTheMaterialLibraryAnObjNames) {
  const std::string obj = "mtllib /etc/passwd\nusemtl steel\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  Assimp::Importer importer;
  auto* io = new UploadOnlyIOSystem(obj, "upload.obj");
  importer.SetIOHandler(io);
  const aiScene* scene = importer.ReadFile(io->name(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  EXPECT_EQ(scene->mMeshes[0]->mNumFaces, 1u);
  bool asked_for_passwd = false;
  for (const std::string& path : io->refused_paths()) asked_for_passwd |= path.find("passwd") != std::string::npos;
  EXPECT_TRUE(asked_for_passwd);
}

}  // namespace
}  // namespace binpick
