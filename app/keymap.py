"""The key map, in one place: the pendant's bindings and the help screen read it."""

from __future__ import annotations

from recordings.markers import KINDS as MARKER_KINDS

# Motor -> (key for +counts, key for -counts): one column of the keyboard each.
JOG_KEYS: dict[str, tuple[str, str]] = {
    "F": ("a", "z"),
    "E": ("s", "x"),
    "D": ("d", "c"),
    "C": ("f", "v"),
    "B": ("g", "b"),
}
GRIP_OPEN_KEY = "h"
GRIP_CLOSE_KEY = "n"
SLOW_KEY = "t"
HARD_HOME_KEY = "H"
# A slip's warning stays on the pendant until a hard home, or until this key says it was seen.
SLIP_ACK_KEY = "K"
SOFT_HOME_KEY = "S"
LEARN_KEY = "l"
STORE_KEY = "enter"
PLAY_KEY = "p"
PAUSE_KEY = "space"
STEP_KEY = "full_stop"
STOP_PROGRAM_KEY = "escape"

# Cartesian jog: key -> (axis, sign). Steps: 1 cm (0.2 cm slow), 5 deg pitch (1 slow).
CARTESIAN_KEYS: dict[str, tuple[str, int]] = {
    "right": ("x", +1),
    "left": ("x", -1),
    "up": ("y", +1),
    "down": ("y", -1),
    "pageup": ("z", +1),
    "pagedown": ("z", -1),
    "right_square_bracket": ("pitch", +1),
    "left_square_bracket": ("pitch", -1),
}

# Vision pane (labs 5 and 6).
VISION_MORE_KEY = "plus,equals_sign"  # + (or = without shift): raise the noise threshold
VISION_LESS_KEY = "minus"
VISION_AUTO_KEY = "a"
VISION_ROI_KEY = "r"
VISION_COLOR_KEY = "c"
VISION_WALK_KEY = "w"
VISION_FINE_KEY = "f"
VISION_PIXELS_KEY = "p"  # true pixels (Kitty graphics / Sixel) <-> the text views; no other pane's key here
VISION_THRESHOLD_KEY = "t"  # the threshold mode: global Otsu -> adaptive -> background difference
VISION_OBJECTS_KEY = "o"  # the objects filter: any (the lab's) <-> blocks
VISION_LEARN_BACKGROUND_KEY = "B"  # shift+b: the shown frame is the empty table (replaces the saved one)
# Lab 6: pixels -> world and pick and place.
VISION_UNDISTORT_KEY = "u"
VISION_ENTER_KEY = "enter"  # on a table row: pick it; over the image: pick the block under the cursor, or place
VISION_CURSOR_KEYS: dict[str, tuple[int, int]] = {  # key -> (rows, cols) in cells of the views
    "up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1),
}
VISION_CURSOR_BIG_STEP = 5  # shift+arrows: this many cells a press
VISION_PAUSE_KEY = PAUSE_KEY  # pause / resume pick and place, as for programs
VISION_STOP_KEY = STOP_PROGRAM_KEY

# The calibration wizards (lab 6), opened from the main screen or the command palette.
WORLD_WIZARD_KEY = "ctrl+l"
INTRINSICS_WIZARD_KEY = "ctrl+b"
# Inside them. The world wizard keeps the pendant's jog keys (a/z ... g/b, h/n, t), so its
# own keys stay off them.
WIZARD_NEXT_KEY = "pagedown"
WIZARD_BACK_KEY = "pageup"
WIZARD_SAVE_KEY = "ctrl+s"
WIZARD_NEW_FRAME_KEY = "u"
WIZARD_ADD_POINT_KEY = "i"
WIZARD_RULER_KEY = "r"
WIZARD_MODEL_KEY = "o"
WIZARD_AUTO_KEY = "A"
WIZARD_SET_OUT_KEY = "L"  # the simulator's blocks set out for the lab's steps (rhino.sim.lab6)
CAPTURE_KEY = "space"
CALIBRATE_KEY = "k"
DROP_VIEW_KEY = "x"
NEXT_POSE_KEY = "m"

# Replay (issue 15): plain seek keys besides ctrl+left/right, which many desktops take.
REPLAY_BACK_KEY = "j"
REPLAY_FORWARD_KEY = "k"
REPLAY_SEEK_S = 5.0
# The replay's timeline and the joint-angle plot (issue 15): keys no pane uses.
TIMELINE_NEXT_KEY = "m"
TIMELINE_PREVIOUS_KEY = "M"
TIMELINE_ZOOM_IN_KEY = "right_curly_bracket"  # }
TIMELINE_ZOOM_OUT_KEY = "left_curly_bracket"  # {
PLOT_KEY = "ctrl+g"
# One symbol a marker kind on the timeline (recordings/markers.py KINDS says what each marks).
TIMELINE_SYMBOLS = {"program": "P", "hanoi": "h", "pick_place": "k", "estop": "!", "error": "x", "capture": "c"}
TIMELINE_LEGEND = "\n".join(f"| `{TIMELINE_SYMBOLS[kind]}` | {what} |" for kind, what in MARKER_KINDS.items())
# Part C (issue 15): export the replay's timeline window (CSVs and frames); no pane or Input uses it.
EXPORT_WINDOW_KEY = "ctrl+o"

ESTOP_KEY = "ctrl+e"
ESTOP_CLEAR_KEY = "ctrl+r"
# The classroom (issue 17): ESTOP_KEY stops the chosen station, this one every station of the
# room (shift: not pressed by chance, and stopping is the safe direction).
ESTOP_ALL_KEY = "E"
CLASSROOM_OPEN_KEY = "enter"

KEYMAP_MARKDOWN = f"""
# rhino-lab keys

## Anywhere
| key | action |
| --- | --- |
| `ctrl+e` | **E-STOP**: halt every motor now (also stops a running program) |
| `ctrl+r` | clear the e-stop |
| `F1`, `F2`, ... | the panes, in tab order (the number is on each tab) |
| `?` | this help (escape or `?` closes it); in a pane's field too (in a dialog's field it is typed) |
| `ctrl+p` | command palette: every action by name (panes, Hanoi, Move, vision toggles, ...) |
| `tab` / `shift+tab` | move the focus |
| `ctrl+q` | quit (the recording is finished and its path printed) |

## Pendant (lab 1)
| key | action |
| --- | --- |
{chr(10).join(f"| `{p}` / `{m}` | jog motor {motor} + / - |" for motor, (p, m) in JOG_KEYS.items())}
| `{GRIP_OPEN_KEY}` / `{GRIP_CLOSE_KEY}` | gripper open / close |
| `{SLOW_KEY}` | slow mode on/off: 1 count a press instead of 10 (SHIFT + Slow) |
| quick presses | add up: 5 presses move 50 counts (merged into one motion); at a joint limit the arm stops there and says so |
| hold a key | jogs continuously (key repeat) and stops within half a second of letting go |
| `{HARD_HOME_KEY}` (shift+h) | Go Hard Home: limit switches, counts zeroed (clears a slip's warning) |
| `{SLIP_ACK_KEY}` (shift+k) | acknowledge a slip's warning without a hard home (the counts stay off the arm) |
| `{SOFT_HOME_KEY}` (shift+s) | Go Soft Home: every encoder back to 0 |
| `{LEARN_KEY}` | learn mode on/off |
| `enter` | in learn mode: store the current counts as a step |
| `{PLAY_KEY}` | play the program (from the top, or resume) |
| `space` | pause / resume |
| `.` | single step: run the next step, then pause |
| `escape` | stop the program |
| arrows | Cartesian jog: x (left/right), y (up/down) in the world frame |
| `pageup` / `pagedown` | Cartesian jog: z up / down |
| `[` / `]` | pitch - / + |

In learn mode, enter stores what you did last, as on the pendant: after a jog,
the current counts; after a gripper key or soft home, that action as a step of
its own (the manual: "Go Soft Home, ENTER"). Enter while the arm moves stores
nothing: wait for it to stop.

Motor letters follow the XR-4's vendor wiring in the robot config (E shoulder,
D elbow, C wrist pitch); the manual's lab 3 example calls the shoulder motor D.
Save, load and start programs from the command palette (ctrl+p).

## Program list (when it has the focus)
| key | action |
| --- | --- |
| `up` / `down` | choose a step |
| `delete` | delete the step |
| `ctrl+up` / `ctrl+down` | move the step up / down |
| `r` | re-teach: replace the step with the current counts |
| `i` | insert the current counts before the step |

## Replay (`rhino-lab replay FILE`)
| key | action |
| --- | --- |
| `ctrl+t` | play / pause |
| `<` / `>` | slower / faster (0.1x to 10x) |
| `{REPLAY_BACK_KEY}` / `{REPLAY_FORWARD_KEY}` (or `ctrl+left` / `ctrl+right`) | {REPLAY_SEEK_S:g} s back / forward (paused or playing) |
| `ctrl+n` | one message (pauses; the header says which topic) |
| `{EXPORT_WINDOW_KEY}` | export the timeline's window: a CSV a main topic and the frames as PNG, into a folder you name |

Every pane shows what it showed at that moment of the session: the recorded
robot, log lines, program, Hanoi run and camera frames; nothing is sent to a robot.

## Timeline and joint plot
| key | action |
| --- | --- |
| `{TIMELINE_NEXT_KEY}` / `{TIMELINE_PREVIOUS_KEY}` (shift+m) | replay: jump to the next / previous marker |
| click the timeline | replay: seek there |
| `}}` / `{{` (or the mouse wheel over the timeline) | replay: zoom the timeline's window in / out around the playhead (the plot and a window export follow it) |
| `{PLOT_KEY}` | show / hide the plot of the joint angles (live: the last minute; replay: the timeline's window) |

In replay the timeline runs across the screen above the footer: the playhead
on a bar from the start to the end of the recording (its time on the left, the
length on the right), and above the bar one symbol a marker:

| symbol | marks |
| --- | --- |
{TIMELINE_LEGEND}

## Vision (labs 5 and 6)
| key | action |
| --- | --- |
| `+` (or `=`) / `-` | noise threshold up / down (x1.5): fewer / more objects |
| `{VISION_AUTO_KEY}` | noise threshold chosen automatically (split of the object sizes) |
| `{VISION_ROI_KEY}` | region of interest on/off: search only the pegboard, not the table around it |
| `{VISION_COLOR_KEY}` | colour mode on/off: also find light blocks a grey threshold loses |
| `{VISION_THRESHOLD_KEY}` | threshold mode: global Otsu (the lab's) -> adaptive (uneven light) -> background difference (once learned) |
| `{VISION_OBJECTS_KEY}` | objects: any (every component over the noise threshold) / blocks (block-like only; the others are listed greyed with their reason) |
| `{VISION_LEARN_BACKGROUND_KEY}` (shift+b) | learn the background: the shown frame is the empty table (clear it first); saved for the next sessions |
| `{VISION_FINE_KEY}` | finer views: Braille dots, 2 x 4 a cell (where the terminal's font has them), or half blocks |
| `{VISION_PIXELS_KEY}` | true pixels (the terminal's own, Kitty graphics or Sixel; chosen at start where it has them) / the text views (half blocks or Braille) |
| `{VISION_WALK_KEY}` | labeling walk-through of a crop (scan one, equivalences, scan two) / back to the views |
| `{VISION_UNDISTORT_KEY}` | undistort frames before thresholding on/off (needs the camera's intrinsics in the calibration) |
| click a view | the pixel's (row, col) in the full image, its world (x_w, y_w) with a calibration, and the object there; it also chooses the walk-through crop |
| left click a block | pick it: above its peg, descend, grip, lift, to the intermediate position |
| right click a free spot | place the held block there: set it down, release, soft home |
| `up` `down` `left` `right` (`shift+up` ...: x{VISION_CURSOR_BIG_STEP}) | move the keyboard cursor over the views |
| `enter` | on the object table: pick that row's block; over the views: pick the block under the cursor, or place the held one there |
| `space` / `escape` | pause or resume / stop a pick and place |

The noise field takes a pixel count or `auto` (enter applies it); `tab` reaches the
object table, whose title is the mode in use; docs/vision-modes.md says when each
mode works. World coordinates are at the block-top plane (all blocks one height).
Without a calibration, make one with `rhino-lab calibrate world` (or the wizard)
and start with `--calibration FILE`.

## Calibration wizards (lab 6)
| key | action |
| --- | --- |
| `{WORLD_WIZARD_KEY}` | world calibration wizard: pixels to the table (lab 6.4.2, appendix C.3) |
| `{INTRINSICS_WIZARD_KEY}` | lens calibration wizard: camera matrix and distortion from a chessboard |

In the world wizard: `{WIZARD_BACK_KEY}` / `{WIZARD_NEXT_KEY}` step back / on; `1` / `2` choose the
table's block as block 1 / 2 (enter or a click fills the next); `{WIZARD_NEW_FRAME_KEY}` a new camera frame;
`{WIZARD_SET_OUT_KEY}` sets the simulator's blocks out for steps 2 to 4 (two on a line parallel to the world y axis);
in step 6 `{WIZARD_ADD_POINT_KEY}` (or enter in y_w) adds the typed point, `{WIZARD_RULER_KEY}` the robot as the ruler (the
gripper's x, y from FK), `delete` removes a point, `{WIZARD_MODEL_KEY}` the model to save, `{WIZARD_AUTO_KEY}` the automatic
calibration (escape stops it); `{WIZARD_SAVE_KEY}` saves; escape closes. The pendant's jog, grip and slow
keys work in the wizard too.

In the lens wizard: `{CAPTURE_KEY}` captures a view (PNG), `{NEXT_POSE_KEY}` the simulator's next board pose,
`{CALIBRATE_KEY}` computes the camera matrix and distortion, `{DROP_VIEW_KEY}` drops the chosen view and refits,
`{WIZARD_SAVE_KEY}` saves; escape closes.

## Kinematics (labs 3 and 4)
Type angles or a target; results update as you type. A message beside the
fields says what is wrong; nothing is sent until the input is valid.
`Move` sends the arm there (joint limits are checked by the controller layer).
Type a measured position r and press `Add` to grow the lab 3 report table;
`Export CSV` writes it (to the path in the field, relative to where you
started rhino-lab).

## Tower of Hanoi (lab 2)
Choose `from`, `to` and `blocks` (tab moves between them; the plan is listed as you
choose), then the buttons (tab to one, enter presses it; or the command palette):

| button | action |
| --- | --- |
| Run | carry the tower out; on the simulator, from the towers as they stand when they are not a fresh tower (after a Stop) |
| Pause / Resume | pause after the current motion / go on |
| Stop | halt the motion now; nothing more is sent (no soft home) |
| Reset scene | simulator only: restack `blocks` blocks at the `from` base, nothing held, the gripper open (the arm stays) |
| Load / Save | the tower bases (TOML) in the path field |
| Teach here | the arm's counts now become the chosen base's level (lab 2 step 4) |

`{HARD_HOME_KEY}` (outside a field) goes hard home here too, as on the pendant (refused while a run is on).
A refusal says why and what to do, under the buttons and in the Log pane.
After a Stop with a block in the gripper, Run says so: press Reset scene (or put the
block on a base with the pendant). The CLI runs more blocks: `rhino-lab hanoi --blocks N`.

## Log (the last pane)
Every action, refusal and error with its time; the same lines are recorded.
"""

CLASSROOM_MARKDOWN = f"""
# rhino-lab classroom keys

One tile a station of the lab room: its robot, what it does, its e-stop, its
last error, its recording, its joint angles and its camera. A tile that has
been silent for 2 s (or whose station left the network) is marked **LOST**,
and comes back by itself when the station does.

| key | action |
| --- | --- |
| arrows (or `tab` / `shift+tab`) | choose a station |
| `{CLASSROOM_OPEN_KEY}` (or a click on its tile) | open that station's panes, read-only and live |
| `{ESTOP_KEY}` | **E-STOP** the chosen station |
| `{ESTOP_ALL_KEY}` (shift+e) | **E-STOP** every station of the room |
| `?` | this help (escape or `?` closes it) |
| `ctrl+q` | quit the classroom (the stations keep running) |

The e-stop is the one command a classroom can send: a station never takes
motion, programs or gripper commands from the network. A station accepts it
only from a classroom that holds the lab's secret (start the classroom with
`--zenoh-config FILE`, the lab's config with its user and password); it
refuses the others and logs them. Each station's answer is shown and kept in
the log line at the bottom.

**The e-stop clears only at the station itself** (its own `{ESTOP_CLEAR_KEY}`): there
is no remote clear.
"""
