"""What is made of a stored study: figures, paired statistics, the safety envelope,
the escape search, replays and their animation. Nothing here runs a study."""
