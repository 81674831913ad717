// core/mesh.hpp - collision meshes: where a URDF's file name points
// (package://, file://, relative or absolute paths) and the triangles in
// it (STL binary or ASCII, OBJ, COLLADA and the other formats of Debian's
// assimp). Load time only.
#ifndef CONTACTD_CORE_MESH_HPP
#define CONTACTD_CORE_MESH_HPP

#include <string>
#include <vector>

#include "core/spatial.hpp"

namespace cd {
namespace mesh {

/* Triangles of one mesh file, scale applied, in the file's own frame. */
struct TriMesh {
    std::vector<double> vertices; /* x, y, z per vertex, m */
    std::vector<int> triangles;   /* three vertex indices per triangle */
    std::string path;             /* the file read */
};

/*
 * Where a mesh file name points.
 *   package://PKG/rest: PKG is looked up, in this order, in package_dirs
 *     (the configuration's model.package_paths), in every entry of
 *     ROS_PACKAGE_PATH and in PREFIX/share/PKG for every PREFIX of
 *     AMENT_PREFIX_PATH. A directory D names PKG when it is PKG itself (its
 *     name, or its package.xml's <name>), or holds it as D/PKG,
 *     D/share/PKG, or further down (package.xml, up to 4 levels).
 *   file:///abs/path, file://rel/path, /abs/path, rel/path: relative paths
 *     are relative to base_dir (the URDF's directory).
 * Returns the path, or "" with *why saying what was searched.
 */
std::string resolve(const std::string &uri, const std::string &base_dir,
                    const std::vector<std::string> &package_dirs, std::string *why);

/*
 * Read the triangles of a mesh file with assimp, the scene's node
 * transforms applied, then scale (per axis). COLLADA files are read as
 * written (no up-axis rotation; their <unit> applies), as ROS tools do.
 * Degenerate triangles are dropped. Returns false with *why on a file that
 * cannot be read or holds no triangle, and on one beyond the bounds below,
 * checked before assimp parses it where the format allows: only a regular
 * file of at most CD_CAP_MESH bytes (core/regular_file.h), XML (COLLADA)
 * nested at most MAX_DEPTH elements deep (assimp and this walk recurse per
 * level: 50 000 levels overflow the stack), a binary STL announcing at most
 * MAX_TRIANGLES triangles, and after the import at most MAX_TRIANGLES
 * triangles and MAX_DEPTH node levels in the scene.
 */
constexpr int MAX_DEPTH = 256;
constexpr long MAX_TRIANGLES = 500000;   // the largest published mesh: 351 394
bool read(const std::string &path, const Vec3 &scale, TriMesh *out, std::string *why);

} // namespace mesh
} // namespace cd

#endif
