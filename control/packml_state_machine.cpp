#include "control/packml_state_machine.hpp"

#include <cstdio>
#include <cstring>

namespace sram {
namespace {

constexpr uint8_t bit(PackmlCommand c) { return static_cast<uint8_t>(1u << static_cast<int>(c)); }

constexpr const char* kStateNames[kPackmlStateCount] = {
    "Stopped", "Resetting", "Idle", "Starting", "Execute", "Holding", "Held", "Unholding",
    "Completing", "Complete", "Stopping", "Aborting", "Aborted", "Clearing"};
constexpr const char* kCommandNames[kPackmlCommandCount] = {"reset", "start", "hold", "unhold",
                                                            "stop", "abort", "clear"};

// Where a command leads from a state where it is allowed.
PackmlState target(PackmlCommand c) {
  switch (c) {
    case PackmlCommand::Reset: return PackmlState::Resetting;
    case PackmlCommand::Start: return PackmlState::Starting;
    case PackmlCommand::Hold: return PackmlState::Holding;
    case PackmlCommand::Unhold: return PackmlState::Unholding;
    case PackmlCommand::Stop: return PackmlState::Stopping;
    case PackmlCommand::Abort: return PackmlState::Aborting;
    case PackmlCommand::Clear: return PackmlState::Clearing;
  }
  return PackmlState::Aborting;
}

void list_allowed(uint8_t mask, char* out, size_t n) {
  size_t used = 0;
  out[0] = '\0';
  for (int i = 0; i < kPackmlCommandCount; ++i) {
    if (!((mask >> i) & 1u)) continue;
    const int w = std::snprintf(out + used, n - used, "%s%s", used ? ", " : "", kCommandNames[i]);
    if (w < 0 || static_cast<size_t>(w) >= n - used) return;
    used += static_cast<size_t>(w);
  }
  if (used == 0) std::snprintf(out, n, "none");
}

}  // namespace

const char* state_name(PackmlState s) {
  const int i = static_cast<int>(s);
  return i >= 0 && i < kPackmlStateCount ? kStateNames[i] : "?";
}

const char* command_name(PackmlCommand c) {
  const int i = static_cast<int>(c);
  return i >= 0 && i < kPackmlCommandCount ? kCommandNames[i] : "?";
}

bool parse_command(const char* name, PackmlCommand* out) {
  if (!name) return false;
  for (int i = 0; i < kPackmlCommandCount; ++i)
    if (std::strcmp(name, kCommandNames[i]) == 0) {
      *out = static_cast<PackmlCommand>(i);
      return true;
    }
  return false;
}

uint8_t allowed_commands(PackmlState s) {
  using C = PackmlCommand;
  const uint8_t stop_abort = bit(C::Stop) | bit(C::Abort);
  switch (s) {
    case PackmlState::Stopped: return bit(C::Reset) | bit(C::Abort);
    case PackmlState::Resetting: return stop_abort;
    case PackmlState::Idle: return bit(C::Start) | stop_abort;
    case PackmlState::Starting: return stop_abort;
    case PackmlState::Execute: return bit(C::Hold) | stop_abort;
    case PackmlState::Holding: return stop_abort;
    case PackmlState::Held: return bit(C::Unhold) | stop_abort;
    case PackmlState::Unholding: return stop_abort;
    case PackmlState::Completing: return stop_abort;
    case PackmlState::Complete: return bit(C::Reset) | stop_abort;
    case PackmlState::Stopping: return bit(C::Abort);
    case PackmlState::Aborting: return 0;
    case PackmlState::Aborted: return bit(C::Clear);
    case PackmlState::Clearing: return bit(C::Abort);
  }
  return 0;
}

PackmlState state_after_completion(PackmlState s) {
  switch (s) {
    case PackmlState::Resetting: return PackmlState::Idle;
    case PackmlState::Starting: return PackmlState::Execute;
    case PackmlState::Execute: return PackmlState::Completing;
    case PackmlState::Holding: return PackmlState::Held;
    case PackmlState::Unholding: return PackmlState::Execute;
    case PackmlState::Completing: return PackmlState::Complete;
    case PackmlState::Stopping: return PackmlState::Stopped;
    case PackmlState::Aborting: return PackmlState::Aborted;
    case PackmlState::Clearing: return PackmlState::Stopped;
    default: return s;
  }
}

bool is_acting(PackmlState s) { return state_after_completion(s) != s; }

Transition PackmlStateMachine::enter(PackmlState to, double t_s, uint64_t id, const char* what,
                                     const char* detail) {
  Transition tr;
  tr.t_s = t_s;
  tr.from = state_;
  tr.to = to;
  tr.command_id = id;
  if (detail && *detail)
    std::snprintf(tr.cause.data(), tr.cause.size(), "%s: %s", what, detail);
  else
    std::snprintf(tr.cause.data(), tr.cause.size(), "%s", what);
  state_ = to;
  entered_t_s_ = t_s;
  ++transitions_;
  return tr;
}

CommandResult PackmlStateMachine::command(PackmlCommand c, uint64_t id, double t_s, const char* detail) {
  if (id != 0) {
    for (const Seen& s : seen_) {
      if (s.id != id) continue;
      CommandResult again = s.result;
      again.duplicate = true;
      if (s.command != c) {
        again.accepted = false;
        again.state = state_;
        std::snprintf(again.reason.data(), again.reason.size(), "command id %llu was already used for %s",
                      static_cast<unsigned long long>(id), command_name(s.command));
      }
      return again;
    }
  }
  CommandResult r;
  if (!is_allowed(state_, c)) {
    char allowed[64];
    list_allowed(allowed_commands(state_), allowed, sizeof allowed);
    std::snprintf(r.reason.data(), r.reason.size(), "%s is not allowed in %s (allowed: %s)", command_name(c),
                  state_name(state_), allowed);
    r.state = state_;
  } else {
    char what[48];
    if (id != 0)
      std::snprintf(what, sizeof what, "command %s (id %llu)", command_name(c), static_cast<unsigned long long>(id));
    else
      std::snprintf(what, sizeof what, "command %s", command_name(c));
    r.transition = enter(target(c), t_s, id, what, detail);
    r.accepted = true;
    r.state = state_;
  }
  if (id != 0) {
    seen_[next_seen_] = Seen{id, c, r};
    next_seen_ = (next_seen_ + 1) % kRememberedIds;
  }
  return r;
}

bool PackmlStateMachine::complete(double t_s, const char* detail, Transition* out) {
  const PackmlState next = state_after_completion(state_);
  if (next == state_) return false;
  const Transition tr = enter(next, t_s, 0, "state complete", detail);
  if (out) *out = tr;
  return true;
}

}  // namespace sram
