"""Camera frames and audio as values, and what is done with them (files, stamps, tones).

Below the session: numpy and Pillow only, no link, no event loop.
"""
