#pragma once
// One exit status for a bad flag in every executable: 2, with CLI11's
// message. CLI11's own codes (105 and up, one per kind of mistake) would tell
// a script only that CLI11 was used.

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace cred {

// Prints the message as CLI11 does (help to stdout, errors to stderr) and
// returns main's status: 0 after --help, 2 after a bad flag.
inline int ParseErrorStatus(const CLI::App& app, const CLI::ParseError& error) {
  // CLI11 checks required options before unknown ones; a mistyped flag is
  // the likelier mistake, so it is named first.
  std::vector<std::string> unknown;
  if (dynamic_cast<const CLI::RequiredError*>(&error) != nullptr) {
    unknown = app.remaining(/*recurse=*/true);
  }
  const int status = unknown.empty() ? app.exit(error) : app.exit(CLI::ExtrasError(unknown));
  return status == 0 ? 0 : 2;
}

// Parses the command line; returns -1 when main goes on, else its status.
inline int ParseFlags(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return ParseErrorStatus(app, error);
  }
  return -1;
}

}  // namespace cred
