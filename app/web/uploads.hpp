// Uploaded files stay in their folder: a name is accepted only as a plain file name of safe
// characters with an expected extension, and the resolved path is checked to lie in the folder.
#pragma once

#include <string>
#include <vector>

namespace sram::web {

/// "" when `name` is a safe file name ending in one of `extensions` (lower case, with the dot);
/// otherwise why not.
std::string upload_name_error(const std::string& name, const std::vector<std::string>& extensions);

/// folder/name after upload_name_error passed and the resolved path lies inside `folder`;
/// throws std::runtime_error otherwise.
std::string path_in_folder(const std::string& folder, const std::string& name);

/// Writes `content` to folder/name (creating the folder). Throws std::runtime_error.
std::string store_upload(const std::string& folder, const std::string& name, const std::string& content,
                         const std::vector<std::string>& extensions);

}  // namespace sram::web
