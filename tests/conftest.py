import os

os.environ.setdefault("SE_OFFLINE", "true")
