// The job's state machine after PackML (ISA-TR88.00.02), without the Suspend branch.
//
//   Stopped --reset--> Resetting --done--> Idle --start--> Starting --done--> Execute
//   Execute --done (path finished)--> Completing --done--> Complete --reset--> Resetting
//   Execute --hold--> Holding --done--> Held --unhold--> Unholding --done--> Execute
//   stop  (from Idle, Resetting, Starting, Execute, Holding, Held, Unholding, Completing, Complete)
//         --> Stopping --done--> Stopped
//   abort (from every state but Aborting and Aborted) --> Aborting --done--> Aborted
//   Aborted --clear--> Clearing --done--> Stopped
//
// The acting states (Resetting, Starting, Holding, Unholding, Completing, Stopping, Aborting,
// Clearing) and Execute end with a state-complete event from whoever does the work (the job
// runner: the robot has stopped, retracted, ...). Stopping is TR88's acting state between a stop
// command and Stopped: the robot must come to rest before the job counts as stopped.
//
// Pure: the caller gives the time; no clock, no I/O, no allocation (causes are fixed-size text).
// Every change of state is returned as a Transition with its cause. Commands carry an id chosen
// by the sender (e.g. the browser): a command whose id was already seen is answered with the
// first answer again and changes nothing, so a retried request is harmless. Id 0 means "no id"
// (internal commands such as the safety supervisor's) and is never deduplicated.
#pragma once

#include <array>
#include <cstdint>

namespace sram {

enum class PackmlState : uint8_t {
  Stopped, Resetting, Idle, Starting, Execute, Holding, Held, Unholding,
  Completing, Complete, Stopping, Aborting, Aborted, Clearing,
};
constexpr int kPackmlStateCount = 14;

enum class PackmlCommand : uint8_t { Reset, Start, Hold, Unhold, Stop, Abort, Clear };
constexpr int kPackmlCommandCount = 7;

/// PackML names: "Stopped", "Execute", ...; commands in lower case: "reset", "start", ...
const char* state_name(PackmlState s);
const char* command_name(PackmlCommand c);
/// Parses a command name ("start"); false when it is none.
bool parse_command(const char* name, PackmlCommand* out);

/// The commands a state accepts, as a bit set (bit i = PackmlCommand i).
uint8_t allowed_commands(PackmlState s);
inline bool is_allowed(PackmlState s, PackmlCommand c) { return (allowed_commands(s) >> static_cast<int>(c)) & 1u; }
/// True for the states left by a state-complete event (the acting states and Execute).
bool is_acting(PackmlState s);
/// The state a state-complete event leads to from s (s itself when s is a wait state).
PackmlState state_after_completion(PackmlState s);

using CauseText = std::array<char, 96>;

struct Transition {
  double t_s = 0;
  PackmlState from = PackmlState::Stopped, to = PackmlState::Stopped;
  uint64_t command_id = 0;        // the command that caused it; 0: an event or internal command
  CauseText cause{};              // "command start (id 7)", "state complete: robot at rest", ...
};

struct CommandResult {
  bool accepted = false;          // the command was valid here and changed the state
  bool duplicate = false;         // the id was seen before: this is the first answer again
  PackmlState state = PackmlState::Stopped;  // the state after the command
  CauseText reason{};             // why it was refused ("start is not allowed in Held; allowed: ...")
  Transition transition;          // valid when accepted (and not duplicate)
};

class PackmlStateMachine {
 public:
  explicit PackmlStateMachine(PackmlState initial = PackmlState::Stopped) : state_(initial) {}

  /// Applies a command at time t_s. `detail` (may be null) is appended to the cause, e.g. the
  /// supervisor's fault name. A refused command changes nothing and says why.
  CommandResult command(PackmlCommand c, uint64_t id, double t_s, const char* detail = nullptr);

  /// The work of the current acting state (or Execute: the path) is done. Returns true and the
  /// transition when the state changed; false in a wait state (Stopped, Idle, Held, Complete,
  /// Aborted), which has no completion.
  bool complete(double t_s, const char* detail, Transition* out);

  PackmlState state() const { return state_; }
  uint8_t allowed() const { return allowed_commands(state_); }
  uint64_t transitions() const { return transitions_; }
  /// When the current state was entered (t_s of the last transition; 0 before any).
  double entered_t_s() const { return entered_t_s_; }

  /// How many command ids are remembered for deduplication (the oldest are forgotten first).
  static constexpr int kRememberedIds = 64;

 private:
  struct Seen {
    uint64_t id = 0;
    PackmlCommand command = PackmlCommand::Reset;
    CommandResult result;
  };
  Transition enter(PackmlState to, double t_s, uint64_t id, const char* what, const char* detail);

  PackmlState state_;
  uint64_t transitions_ = 0;
  double entered_t_s_ = 0;
  std::array<Seen, kRememberedIds> seen_{};
  int next_seen_ = 0;
};

}  // namespace sram
