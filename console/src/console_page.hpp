#pragma once
// The console's page: one HTML file with its script and style (console_page.cpp).
namespace rigmpc {
const char* ConsolePageHtml() noexcept;
}
