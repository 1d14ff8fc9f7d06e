"""ProMP-augmented behavioural cloning for peg-in-hole assembly.

Reference implementation of Zang et al. (2023), "Peg-in-hole assembly skill
imitation learning method based on ProMPs under task geometric
representation", Front. Neurorobot. 17:1320251, as a DVC pipeline.
"""

__version__ = "0.1.0"
