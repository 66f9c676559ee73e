#include "mesh/mesh_wire.h"

#include <cstring>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

namespace {

constexpr char kMagic[8] = {'S', 'L', 'M', 'E', 'S', 'H', '1', '\n'};
constexpr std::uint32_t kMaxMessage = 4096;

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
void put_array(std::string& out, const std::vector<T>& v) {
  if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
void put_strings(std::string& out, const std::vector<std::string>& v) {
  put(out, std::uint64_t(v.size()));
  for (const std::string& s : v) put(out, std::uint64_t(s.size())), out += s;
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : rest_(bytes) {}
  template <class T>
  T get() {
    T v;
    need(sizeof v);
    std::memcpy(&v, rest_.data(), sizeof v);
    rest_.remove_prefix(sizeof v);
    return v;
  }
  template <class T>
  void get_array(std::vector<T>& v, std::uint64_t n) {
    if (n > rest_.size() / sizeof(T)) malformed("an array longer than the reply");
    v.resize(std::size_t(n));
    if (n) std::memcpy(v.data(), rest_.data(), std::size_t(n) * sizeof(T));
    rest_.remove_prefix(std::size_t(n) * sizeof(T));
  }
  std::string_view take(std::size_t n) {
    need(n);
    const std::string_view s = rest_.substr(0, n);
    rest_.remove_prefix(n);
    return s;
  }
  bool done() const { return rest_.empty(); }
  std::vector<std::string> get_strings() {
    const std::uint64_t n = get<std::uint64_t>();
    if (n > rest_.size() / 8) malformed("more strings than bytes");
    std::vector<std::string> v(static_cast<std::size_t>(n));
    for (std::string& s : v) {
      const std::uint64_t length = get<std::uint64_t>();
      if (length > rest_.size()) malformed("a string longer than the reply");
      s = std::string(take(std::size_t(length)));
    }
    return v;
  }
  [[noreturn]] static void malformed(const char* what) {
    throw RunError(fmt::format("the mesh importer's reply is malformed ({})", what));
  }

 private:
  void need(std::size_t n) const {
    if (rest_.size() < n) malformed("it ends early");
  }
  std::string_view rest_;
};

}  // namespace

std::string encode_import_reply(const Mesh& m) {
  std::string out(kMagic, sizeof kMagic);
  put(out, std::uint32_t(ImportStatus::kOk));
  for (std::uint64_t n :
       {m.positions.size(), m.triangles.size(), m.polygons.size(), m.normals.size(),
        m.normal_corners.size(), m.materials.size(), m.material_of.size(), m.degenerate})
    put(out, n);
  put_array(out, m.positions);
  put_array(out, m.triangles);
  put_array(out, m.polygons);
  put_array(out, m.normals);
  put_array(out, m.normal_corners);
  for (const Material& mat : m.materials) {
    put(out, mat.ka), put(out, mat.kd), put(out, mat.ks), put(out, mat.ns);
  }
  put_array(out, m.material_of);
  put(out, std::uint64_t(m.uvs.size())), put(out, std::uint64_t(m.uv_corners.size()));
  put_array(out, m.uvs);
  put_array(out, m.uv_corners);
  put_strings(out, m.texture_files);
  put_strings(out, m.embedded);
  put_strings(out, m.material_names);
  put_strings(out, m.warnings);
  return out;
}

std::string encode_import_error(ImportStatus status, std::string_view message) {
  std::string out(kMagic, sizeof kMagic);
  put(out, std::uint32_t(status));
  const std::uint32_t n = std::uint32_t(std::min<std::size_t>(message.size(), kMaxMessage));
  put(out, n);
  out.append(message.data(), n);
  return out;
}

namespace {

// What the rest of shadelab relies on of a reply's mesh: every array's count and every index in
// range, the warnings one line each.
void check_reply_mesh(Mesh& m) {
  if (!m.material_names.empty() && m.material_names.size() != m.materials.size())
    Reader::malformed("material names ≠ materials");
  for (std::string& w : m.warnings) {
    if (w.size() > kMaxMessage) Reader::malformed("an overlong warning");
    for (char& c : w)
      if (c == '\n' || c == '\r') c = ' ';
  }
  if (!m.uv_corners.empty() && m.uv_corners.size() != m.triangles.size())
    Reader::malformed("uv corners ≠ triangles");
  if (!m.uvs.empty() && m.uv_corners.empty() && m.uvs.size() != m.positions.size())
    Reader::malformed("uvs ≠ positions");
  for (const glm::uvec3& c : m.uv_corners)
    if (c.x >= m.uvs.size() || c.y >= m.uvs.size() || c.z >= m.uvs.size())
      Reader::malformed("a uv index out of range");
  if (!m.texture_files.empty() && m.texture_files.size() != m.materials.size())
    Reader::malformed("textures ≠ materials");
  // What the rest of shadelab relies on: one polygon per triangle, corners for every triangle.
  if (m.polygons.size() != m.triangles.size()) Reader::malformed("polygons ≠ triangles");
  if (!m.normal_corners.empty() && m.normal_corners.size() != m.triangles.size())
    Reader::malformed("normal corners ≠ triangles");
  if (!m.material_of.empty() && m.material_of.size() != m.triangles.size())
    Reader::malformed("materials ≠ triangles");
  for (const glm::uvec3& c : m.normal_corners)
    if (c.x >= m.normals.size() || c.y >= m.normals.size() || c.z >= m.normals.size())
      Reader::malformed("a normal index out of range");
  for (std::uint32_t k : m.material_of)
    if (k != std::uint32_t(-1) && k >= m.materials.size())
      Reader::malformed("a material index out of range");
}

}  // namespace

ImportReply decode_import_reply(std::string_view bytes) {
  Reader r(bytes);
  if (r.take(sizeof kMagic) != std::string_view(kMagic, sizeof kMagic))
    Reader::malformed("no header");
  ImportReply reply;
  const std::uint32_t status = r.get<std::uint32_t>();
  if (status == std::uint32_t(ImportStatus::kBadInput) ||
      status == std::uint32_t(ImportStatus::kOutOfMemory)) {
    reply.status = ImportStatus(status);
    const std::uint32_t n = r.get<std::uint32_t>();
    if (n > kMaxMessage) Reader::malformed("an overlong message");
    reply.message = std::string(r.take(n));
    for (char& c : reply.message)
      if (c == '\n' || c == '\r') c = ' ';
  } else if (status == std::uint32_t(ImportStatus::kOk)) {
    std::uint64_t n[8];
    for (auto& v : n) v = r.get<std::uint64_t>();
    Mesh& m = reply.mesh;
    r.get_array(m.positions, n[0]);
    r.get_array(m.triangles, n[1]);
    r.get_array(m.polygons, n[2]);
    r.get_array(m.normals, n[3]);
    r.get_array(m.normal_corners, n[4]);
    if (n[5] > bytes.size() / 40) Reader::malformed("more materials than bytes");
    m.materials.resize(std::size_t(n[5]));
    for (Material& mat : m.materials) {
      mat.ka = r.get<glm::vec3>(), mat.kd = r.get<glm::vec3>(), mat.ks = r.get<glm::vec3>();
      mat.ns = r.get<float>();
    }
    r.get_array(m.material_of, n[6]);
    m.degenerate = std::size_t(n[7]);
    const std::uint64_t uvs = r.get<std::uint64_t>(), uv_corners = r.get<std::uint64_t>();
    r.get_array(m.uvs, uvs);
    r.get_array(m.uv_corners, uv_corners);
    m.texture_files = r.get_strings();
    m.embedded = r.get_strings();
    m.material_names = r.get_strings();
    m.warnings = r.get_strings();
    check_reply_mesh(m);
  } else {
    Reader::malformed("an unknown status");
  }
  if (!r.done()) Reader::malformed("bytes after the end");
  return reply;
}

}  // namespace shadelab
