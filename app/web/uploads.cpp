#include "app/web/uploads.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace sram::web {

namespace fs = std::filesystem;

std::string upload_name_error(const std::string& name, const std::vector<std::string>& extensions) {
  if (name.empty()) return "no file name";
  if (name.size() > 100) return "file name longer than 100 characters";
  if (name[0] == '.') return "file name starts with '.'";
  if (name.find("..") != std::string::npos) return "file name contains '..'";
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-'))
      return std::string("file name contains '") + (c == '/' || c == '\\' ? std::string(1, c) : "a character") +
             "' (only letters, digits, '.', '_', '-')";
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const auto& ext : extensions)
    if (lower.size() > ext.size() && lower.compare(lower.size() - ext.size(), ext.size(), ext) == 0) return "";
  std::string list;
  for (const auto& ext : extensions) list += (list.empty() ? "" : ", ") + ext;
  return "file name must end in " + list;
}

std::string path_in_folder(const std::string& folder, const std::string& name) {
  const fs::path base = fs::weakly_canonical(fs::absolute(folder));
  const fs::path p = fs::weakly_canonical(base / name);
  if (p.parent_path() != base) throw std::runtime_error("'" + name + "' resolves outside its folder");
  return p.string();
}

std::string store_upload(const std::string& folder, const std::string& name, const std::string& content,
                         const std::vector<std::string>& extensions) {
  const std::string why = upload_name_error(name, extensions);
  if (!why.empty()) throw std::runtime_error(why);
  fs::create_directories(folder);
  const std::string path = path_in_folder(folder, name);
  if (fs::is_symlink(path)) throw std::runtime_error("'" + name + "' is a symbolic link");
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(content.data(), static_cast<std::streamsize>(content.size()));
  if (!f) throw std::runtime_error("cannot write '" + name + "'");
  return path;
}

}  // namespace sram::web
