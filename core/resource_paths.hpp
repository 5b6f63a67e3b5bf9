#pragma once
/// \file resource_paths.hpp
/// Where GimbalLab finds its data folders (protocols, device profiles, lessons): one search
/// path for every reader, the same in the GUI, the CLI and the tests.
///
/// For a kind of data (the folder name: "protocols", "devices", "lessons") the folders are, in
/// order of precedence (the first definition of a name wins):
///  1. the user's folder: $XDG_DATA_HOME/gimballab/<kind> (default ~/.local/share/gimballab),
///     where a lab keeps its own protocols and profiles, and may replace a bundled one;
///  2. $GIMBALLAB_RESOURCES/<kind> when that variable is set (a resources folder chosen by
///     hand: tests, a checked-out tree);
///  3. the installed data next to the executable: <prefix>/share/gimballab/<kind>, where
///     <prefix> is the folder above the one holding the running executable (/proc/self/exe),
///     so an installed or unpacked package finds its own data wherever it was put;
///  4. each of $XDG_DATA_DIRS (default /usr/local/share:/usr/share) + /gimballab/<kind>;
///  5. only for a program run from its build tree (its executable lies below the build folder
///     and has no share/gimballab beside it): the source tree's resources/<kind>. An installed
///     program never reads the source tree.
/// Folders are listed whether they exist or not (readers skip missing ones); a folder reached
/// twice is listed once, at its first place.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gimballab::core {

/// The data folders of `kind` in order of precedence (see the file comment).
std::vector<std::string> dataSearchPath(std::string_view kind);

/// The user's data folder of `kind`: $XDG_DATA_HOME/gimballab/<kind>, or
/// ~/.local/share/gimballab/<kind>; empty when neither XDG_DATA_HOME nor HOME is set.
std::string userDataDir(std::string_view kind);

/// The running executable's path (/proc/self/exe), empty when it cannot be read.
std::string executablePath();

/// <prefix>/share/gimballab for the running executable when that folder exists, else nullopt.
std::optional<std::string> installedDataDir();

/// True when the running executable is a build-tree binary (below the build folder it was
/// built in, with no installed data beside it): only then is the source tree searched.
bool runFromBuildTree();

/// The installed documentation folder (<prefix>/share/doc/gimballab) when it exists, else the
/// source tree's docs/ for a build-tree binary, else nullopt.
std::optional<std::string> docsDir();

}  // namespace gimballab::core
