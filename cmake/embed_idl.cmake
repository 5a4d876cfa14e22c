# cmake -DIDL_DIR=<dir> -DOUT=<file.cpp> -P embed_idl.cmake
# Writes the IDL files' text into a C++ table (armada::messages::schema_text):
# the recorder stores it as each channel's omgidl schema.
file(GLOB idl_files ${IDL_DIR}/*.idl)
list(SORT idl_files)
set(body "// Generated from idl/*.idl by cmake/embed_idl.cmake: a build product.\n#include <string_view>\n#include <utility>\n#include <vector>\nnamespace armada::messages {\nconst std::vector<std::pair<std::string_view, std::string_view>>& idl_files() {\n    static const std::vector<std::pair<std::string_view, std::string_view>> files{\n")
foreach(idl ${idl_files})
  get_filename_component(stem ${idl} NAME_WE)
  file(READ ${idl} text)
  string(APPEND body "        {\"${stem}\", R\"armada_idl(${text})armada_idl\"},\n")
endforeach()
string(APPEND body "    };\n    return files;\n}\n}  // namespace armada::messages\n")
file(WRITE ${OUT} "${body}")
