"""The driver side of the GUI tests: a virtual screen (Xvfb), a real Blender window on it, and
real input events (xdotool). ``Session`` starts both and talks to tests/gui/blender_side.py."""

import json
import os
import shutil
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
WIDTH, HEIGHT = 1600, 900


def missing_tools():
    return [t for t in ("Xvfb", "xdotool", "blender") if shutil.which(t) is None]


class BlenderGone(RuntimeError):
    pass


class Session:
    def __init__(self, folder=None):
        self.folder = folder or tempfile.mkdtemp(prefix="lanteri-gui-")
        os.makedirs(self.folder, exist_ok=True)
        self.next_id = 0
        read, write = os.pipe()
        self.xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0",
                                      f"{WIDTH}x{HEIGHT}x24", "-nolisten", "tcp"],
                                     pass_fds=(write,), stderr=subprocess.DEVNULL)
        os.close(write)
        with os.fdopen(read) as f:
            self.display = ":" + f.readline().strip()
        self.env = dict(os.environ, DISPLAY=self.display)
        self.env.pop("PYTHONPATH", None)
        self.log = open(os.path.join(self.folder, "blender.log"), "w")
        self.blender = subprocess.Popen(
            ["blender", "--factory-startup", "--window-geometry", "0", "0", str(WIDTH),
             str(HEIGHT), "--python", os.path.join(HERE, "blender_side.py"), "--", self.folder],
            env=self.env, stdout=self.log, stderr=subprocess.STDOUT)
        self.call("result = 1", timeout=120)  # up and polling
        time.sleep(0.5)
        # the splash screen closes on a click outside it (the status bar)
        self.click(WIDTH - 40, HEIGHT - 8)
        self.pause(0.5)
        # no window manager on the virtual screen: give Blender's window the keyboard
        self.xdotool("search", "--onlyvisible", "--name", "Blender", "windowfocus")
        self.pause(0.2)

    # -- talking to Blender
    def call(self, code, timeout=60):
        self.next_id += 1
        path = os.path.join(self.folder, "command.json")
        with open(path + ".part", "w") as f:
            json.dump({"id": self.next_id, "code": code}, f)
        os.replace(path + ".part", path)
        reply_path = os.path.join(self.folder, f"reply-{self.next_id}.json")
        deadline = time.time() + timeout
        while not os.path.exists(reply_path):
            if self.blender.poll() is not None:
                raise BlenderGone(f"Blender exited with {self.blender.returncode}; "
                                  f"log: {self.tail()}")
            if time.time() > deadline:
                raise TimeoutError(f"Blender did not answer in {timeout} s: {code[:80]}")
            time.sleep(0.03)
        with open(reply_path) as f:
            reply = json.load(f)
        if reply["error"]:
            raise RuntimeError(reply["error"])
        return reply["result"]

    def state(self):
        return self.call("result = state()")

    def tail(self, n=3000):
        self.log.flush()
        with open(os.path.join(self.folder, "blender.log")) as f:
            return f.read()[-n:]

    # -- real input events
    def xdotool(self, *args):
        subprocess.run(["xdotool", *map(str, args)], env=self.env, check=True)

    def move(self, x, y):
        self.xdotool("mousemove", int(x), int(y))

    def click(self, x, y, button=1):
        self.move(x, y)
        time.sleep(0.05)
        self.xdotool("click", button)

    def key(self, *keys):
        self.xdotool("key", "--delay", 40, *keys)

    def pause(self, seconds):
        time.sleep(seconds)

    def geometry(self):
        return self.call("result = geometry()")

    def viewport_point(self, fx=0.35, fy=0.5):
        x, y, w, h = self.geometry()["WINDOW"]
        return x + w * fx, y + h * fy

    def screenshot(self, path):
        self.call(f"""
with override():
    bpy.ops.screen.screenshot(filepath={path!r})
result = True
""")
        return path

    def close(self):
        if self.blender.poll() is None:
            try:
                self.call("bpy.app.timers.register(lambda: bpy.ops.wm.quit_blender(), "
                          "first_interval=0.1)\nresult = 1", timeout=10)
                self.blender.wait(20)
            except Exception:
                self.blender.kill()
                self.blender.wait()
        self.xvfb.terminate()
        self.xvfb.wait()
        self.log.close()
