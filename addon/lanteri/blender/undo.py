"""One undo step per Live session.

While Live runs, Blender would push an undo step for every slider the artist moves (each UI change
of an object's property is a step of its own), so one Ctrl+Z after Live would take back only the
last slider. Blender offers no way to group steps or to mark a property as not undoable, so while
Live runs in Object Mode the preference *Undo Steps* is held at 0, which makes Blender skip every
push, and it is put back before Live ends on every exit path. Then:

- Enter pushes exactly one step, "Stylize Live" (the operator's UNDO option), and the step before
  it is the state before Live: one Ctrl+Z brings back the shape keys and the sliders as they were;
- Esc pushes none (the operator is cancelled) and restores everything itself.

Outside Object Mode (sculpting or editing during Live) the preference is back to the artist's
value, so strokes and edits keep their own undo steps. The preferences' "changed" flag is put back
as it was, so holding the value never makes Blender auto-save the preferences. Should Blender quit
or crash while Live holds it (and save the preferences with 0), a note in Blender's config folder
keeps the artist's value, and the add-on puts it back when it next registers (``recover``).
"""

import os

import bpy

_held = None  # the artist's undo_steps while held, else None
NOTE_NAME = "lanteri_held_undo_steps.txt"


def _note_path():
    try:
        folder = bpy.utils.user_resource("CONFIG", path="", create=True)
    except (TypeError, ValueError, OSError, AttributeError):
        return None
    return os.path.join(folder, NOTE_NAME) if folder else None


def _write_note(steps):
    path = _note_path()
    if path is None:
        return
    try:
        with open(path, "w", encoding="utf-8") as note:
            note.write(str(int(steps)))
    except OSError:
        pass  # a read-only config folder: holding still works, recovery does not


def _remove_note():
    path = _note_path()
    if path is not None and os.path.exists(path):
        try:
            os.remove(path)
        except OSError:
            pass


def recover():
    """At register: the artist's Undo Steps back if a Live session ended without giving them back
    (Blender quit or crashed during Live and saved the preferences with 0)."""
    path = _note_path()
    if path is None or not os.path.exists(path) or _held is not None:
        return
    preferences = _preferences()
    try:
        with open(path, encoding="utf-8") as note:
            steps = int(note.read().strip())
    except (OSError, ValueError):
        steps = None
    if preferences is not None and steps is not None and preferences.edit.undo_steps == 0:
        preferences.edit.undo_steps = steps
        preferences.is_dirty = True  # saved again with the artist's value
    _remove_note()


def _preferences():
    try:
        return bpy.context.preferences
    except AttributeError:  # restricted context (registering)
        return None


def hold():
    """Stops Blender from pushing undo steps (Live in Object Mode)."""
    global _held
    preferences = _preferences()
    if _held is not None or preferences is None:
        return
    dirty = preferences.is_dirty
    _held = preferences.edit.undo_steps
    _write_note(_held)
    preferences.edit.undo_steps = 0
    preferences.is_dirty = dirty


def release():
    """Gives Blender back the artist's number of undo steps (safe to call any time)."""
    global _held
    preferences = _preferences()
    if _held is None or preferences is None:
        return
    steps, _held = _held, None
    dirty = preferences.is_dirty
    preferences.edit.undo_steps = steps
    preferences.is_dirty = dirty
    _remove_note()


def held():
    return _held is not None
