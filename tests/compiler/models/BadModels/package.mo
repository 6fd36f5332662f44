package BadModels "Models the compiler must reject with a clear message"
  model Unbalanced "Two equations for three unknowns"
    Real x(start = 0, fixed = true);
    Real y;
    Real z;
  equation
    der(x) = y;
    y = 2 * x;
  end Unbalanced;

  model Overdetermined "The same unknown fixed twice"
    Real x(start = 0, fixed = true);
    Real y;
  equation
    der(x) = y;
    y = 1;
    y = 2 * time;
  end Overdetermined;
end BadModels;
