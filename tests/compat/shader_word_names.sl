// Case 5 (W2002): shader-type words as variable names.
surface shader_word_names(float light = 0.75)  // expect: W2002
{
    color surface = Cs * light;  // expect: W2002
    float displacement = s;  // expect: W2002
    Ci = surface * displacement;
}
