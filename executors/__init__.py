"""Built-in executor backends, installed as ``foonkit.executors``.

Each backend turns a plan and a scene into an execution trace and is registered under the
``foonkit.executors`` entry-point group in foonkit's own pyproject.
"""
