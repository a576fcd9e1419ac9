"""Built-in recognizer backends, installed as ``foonkit.recognizers``.

Each backend turns a recording into a detections file and is registered under the
``foonkit.recognizers`` entry-point group in foonkit's own pyproject.
"""
