package WhenModels "A model using when"
  model Bounce "when-equations are not supported"
    Real h(start = 1, fixed = true);
    Real v(start = 0, fixed = true);
  equation
    der(h) = v;
    der(v) = -9.81;
    when h < 0 then
      reinit(v, -0.8 * pre(v));
    end when;
  end Bounce;
end WhenModels;
