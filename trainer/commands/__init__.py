"""The trainer's command-line commands (``tfswalk train``, ``evaluate``, ``compare``, ``play``, ``render``)."""
