"""Pure, vectorised numpy maths of the method: rigid fits, SE(3) helpers, features."""
