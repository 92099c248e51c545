// Mesh files by extension: STL through our reader, everything else through assimp.
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "tools/sitl/world/mesh_io.hpp"

namespace gatsbi::sitl {
namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// Walks the node tree, applying each node's transform to its meshes (COLLADA worlds place their
// geometries with node matrices).
void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, std::vector<Triangle>& out,
             std::size_t max_triangles, bool& too_many) {
  const aiMatrix4x4 m = parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes && !too_many; ++i) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines are not surfaces
      if (out.size() >= max_triangles) {
        too_many = true;
        return;
      }
      Vec3 v[3];
      for (int k = 0; k < 3; ++k) {
        const unsigned idx = face.mIndices[k];
        if (idx >= mesh->mNumVertices) continue;
        const aiVector3D p = m * mesh->mVertices[idx];
        v[k] = Vec3(p.x, p.y, p.z);
      }
      out.push_back({v[0], v[1], v[2], SurfaceTag::kInfrastructure});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren && !too_many; ++c)
    collect(scene, node->mChildren[c], m, out, max_triangles, too_many);
}

Result<LoadedMesh> loadWithAssimp(const std::string& path, const MeshLimits& limits) {
  Assimp::Importer importer;
  // Keep the file's own frame: the CONTRACT says the world frame is the mesh's frame, and --up
  // names the up axis. Without this, assimp rotates Z_UP COLLADA files to Y up.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_SortByPType);
  if (scene == nullptr) return Result<LoadedMesh>::failure(std::string("assimp: ") + importer.GetErrorString());
  if (scene->mRootNode == nullptr || scene->mNumMeshes == 0)
    return Result<LoadedMesh>::failure("mesh is empty (no geometry in " + path + ")");
  std::size_t declared = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) declared += scene->mMeshes[i]->mNumFaces;
  if (declared > limits.max_triangles)
    return Result<LoadedMesh>::failure("mesh has " + std::to_string(declared) + " faces (limit " +
                                       std::to_string(limits.max_triangles) + ")");
  LoadedMesh out;
  bool too_many = false;
  collect(scene, scene->mRootNode, aiMatrix4x4(), out.triangles, limits.max_triangles, too_many);
  if (too_many) return Result<LoadedMesh>::failure("mesh has more than " + std::to_string(limits.max_triangles) + " triangles");
  const std::string ext = lowerExtension(path);
  out.format = ext == ".dae" ? "collada" : ext.empty() ? "assimp" : ext.substr(1);
  return Result<LoadedMesh>::success(std::move(out));
}

}  // namespace

Result<LoadedMesh> loadMeshFile(const std::string& path, UpAxis up, const MeshLimits& limits) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Result<LoadedMesh>::failure("no such mesh file: " + path);
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Result<LoadedMesh>::failure("cannot stat " + path);
  if (size > limits.max_file_bytes)
    return Result<LoadedMesh>::failure("mesh file is " + std::to_string(size) + " bytes (limit " +
                                       std::to_string(limits.max_file_bytes) + ")");
  LoadedMesh mesh;
  if (lowerExtension(path) == ".stl") {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Result<LoadedMesh>::failure("cannot open " + path);
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    StlParse p = parseStl(bytes, limits);
    if (p.error != StlError::kNone)
      return Result<LoadedMesh>::failure("bad STL (" + std::string(toString(p.error)) + "): " + p.detail);
    mesh.triangles = std::move(p.triangles);
    mesh.format = p.ascii ? "stl-ascii" : "stl-binary";
  } else {
    Result<LoadedMesh> r = loadWithAssimp(path, limits);
    if (!r) return r;
    mesh = std::move(r.value());
  }
  Result<bool> check = checkMesh(mesh.triangles, limits);
  if (!check) return Result<LoadedMesh>::failure(check.error());
  for (Triangle& t : mesh.triangles) {
    t.a_enu_m = meshToWorld(t.a_enu_m, up);
    t.b_enu_m = meshToWorld(t.b_enu_m, up);
    t.c_enu_m = meshToWorld(t.c_enu_m, up);
  }
  const auto before = mesh.triangles.size();
  std::erase_if(mesh.triangles, [](const Triangle& t) { return !(t.area_m2() > 1e-12); });
  mesh.degenerate_dropped = before - mesh.triangles.size();
  return Result<LoadedMesh>::success(std::move(mesh));
}

}  // namespace gatsbi::sitl
