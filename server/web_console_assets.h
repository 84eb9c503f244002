#pragma once
// The live cell page's HTML shells, stylesheet and script (server/web_console.h serves them). No external assets:
// the pages work offline; the script fetches the page's JSON every few seconds and redraws without a reload.
// Data is put into the DOM as text only (never parsed as HTML), so names and reasons cannot inject markup.

#include <string>

namespace binpick::server {

extern const char kWebConsoleCss[];
extern const char kWebConsoleJs[];

// `s` with &, <, >, " and ' escaped for HTML text and attribute values.
std::string HtmlEscape(const std::string& s);
// The overview page (its script reads /api/overview).
std::string OverviewHtml();
// The page of `cell` ("cells/x"; its script reads /api/cells/x).
std::string CellHtml(const std::string& cell);
// The token form (a GET of /login?token=...), with `message` above it.
std::string LoginHtml(const std::string& message);
// An error page: the code and `message`, a link to the overview.
std::string ErrorHtml(int code, const std::string& message);

}  // namespace binpick::server
