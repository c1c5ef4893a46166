#include "firmware/setup/command_line.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

namespace firmware::setup {

CommandLine::CommandLine() : app_(std::make_unique<CLI::App>()) {
  app_->set_help_flag();  // the programs print their own usage
  app_->allow_extras(true);
  app_->add_flag_callback("-h,--help", [this] { help_ = true; })->trigger_on_parse();
}

CommandLine::~CommandLine() = default;

void CommandLine::option(const std::string& name, ValueParser parse) {
  app_->add_option_function<std::string>(name,
                                         [parse = std::move(parse)](const std::string& value) {
                                           if (std::string error = parse(value); !error.empty()) {
                                             throw CLI::ValidationError(error);
                                           }
                                         })
      ->trigger_on_parse()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

void CommandLine::flag(const std::string& name, std::function<void()> set) {
  app_->add_flag_callback(name, std::move(set))->trigger_on_parse();
}

std::string CommandLine::parse(std::span<const std::string_view> tokens,
                               std::vector<std::string_view>* rest) {
  std::vector<std::string> args(tokens.begin(), tokens.end());
  std::reverse(args.begin(), args.end());  // CLI11 takes them last first
  try {
    app_->parse(args);
  } catch (const CLI::ArgumentMismatch& e) {
    // "--name: 1 required TEXT missing": the option's name, in our words.
    const std::string text = e.what();
    return text.substr(0, text.find(':')) + ": missing value";
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  // The extras, in order, as the caller's tokens.
  std::size_t next = 0;
  for (const std::string& extra : app_->remaining()) {
    while (next < tokens.size() && tokens[next] != extra) ++next;
    if (rest == nullptr) return "unknown option '" + extra + "'";
    if (next < tokens.size()) rest->push_back(tokens[next++]);
  }
  return {};
}

std::string parseEndpoint(std::string_view name, std::string_view text, rt::Ipv4Endpoint& out) {
  const std::optional<rt::Ipv4Endpoint> parsed = rt::parseEndpoint(text, out.port);
  if (!parsed) {
    return std::string(name) + ": not an IPv4 address with an optional port (0-65535): '" +
           std::string(text) + "'";
  }
  out = *parsed;
  return {};
}

std::string oneOf(std::span<const std::string_view> names) {
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) text += i + 1 == names.size() ? " or " : ", ";
    text += names[i];
  }
  return text;
}

std::optional<int> finish(std::string_view program, const std::string& error, bool help,
                          const std::string& usage) {
  if (!error.empty()) {
    std::fprintf(stderr, "%.*s: %s\n%s", static_cast<int>(program.size()), program.data(),
                 error.c_str(), usage.c_str());
    return kExitUsage;
  }
  if (help) {
    std::fputs(usage.c_str(), stdout);
    return kExitHelp;
  }
  return std::nullopt;
}

std::vector<std::string_view> tokens(int argc, char** argv) {
  return argc > 1 ? std::vector<std::string_view>(argv + 1, argv + argc)
                  : std::vector<std::string_view>{};
}

}  // namespace firmware::setup
