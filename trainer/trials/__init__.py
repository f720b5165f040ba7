"""Trial rules (pure): where a trial starts, how long it runs, how it is judged and scored."""
