#pragma once
// The lunar lander's Box2D world (Box2D 2.4, <box2d/box2d.h>): the ground, the lander and its legs on
// revolute joints, built in Gymnasium 0.29.1's order, and the contact detector. Only code that links
// Box2D includes this (CMake: gbrl::box2d_envs, which defines GBRL_HAS_BOX2D).

#include "gbrl/rl/envs/lunar_lander/rules.hpp"

#include <box2d/box2d.h>

#include <algorithm>
#include <array>
#include <compare>
#include <cstddef>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace gbrl::lunar {

/// Which bodies touch which ground edges: body 0 the lander, 1 legs[0], 2 legs[1]; edge 0 the bottom
/// edge (0, 0)-(W, 0), edges 1..10 the terrain from left to right.
struct touching_contact {
    int body = 0;
    int edge = 0;

    friend auto operator<=>(const touching_contact&, const touching_contact&) = default;
};

/// A body's mass data as Box2D 2.3 (Gymnasium's engine) computes it for one polygon fixture: the
/// polygon's area, centre and inertia about the origin by b2PolygonShape::ComputeMass of 2.3, with the
/// reference point at the vertices' mean (2.4 takes the first vertex, which rounds differently: the
/// lander's inertia and centre of mass would differ by 4 and 5 ulps), then the centre as
/// b2Body::ResetMassData leaves it, (mass * centre) * (1 / mass). Given to b2Body::SetMassData, which
/// derives the inertia about the centre as 2.3 does, the bodies get Gymnasium's masses bit for bit.
/// Plain float arithmetic, as Box2D's.
[[nodiscard]] inline b2MassData box2d_23_mass_data(const b2PolygonShape& shape, float density) {
    const int32 count = shape.m_count;
    float sx = 0.0f, sy = 0.0f;
    for (int32 i = 0; i < count; ++i) {
        sx += shape.m_vertices[i].x;
        sy += shape.m_vertices[i].y;
    }
    const float inv_count = 1.0f / static_cast<float>(count);
    sx *= inv_count;
    sy *= inv_count;
    const float k_inv3 = 1.0f / 3.0f;
    float cx = 0.0f, cy = 0.0f, area = 0.0f, inertia = 0.0f;
    for (int32 i = 0; i < count; ++i) {
        const b2Vec2& p1 = shape.m_vertices[i];
        const b2Vec2& p2 = shape.m_vertices[i + 1 < count ? i + 1 : 0];
        const float ex1 = p1.x - sx, ey1 = p1.y - sy;
        const float ex2 = p2.x - sx, ey2 = p2.y - sy;
        const float d = ex1 * ey2 - ey1 * ex2;
        const float triangle_area = 0.5f * d;
        area += triangle_area;
        const float weight = triangle_area * k_inv3;
        cx += weight * (ex1 + ex2);
        cy += weight * (ey1 + ey2);
        const float intx2 = ex1 * ex1 + ex2 * ex1 + ex2 * ex2;
        const float inty2 = ey1 * ey1 + ey2 * ey1 + ey2 * ey2;
        inertia += (0.25f * k_inv3 * d) * (intx2 + inty2);
    }
    b2MassData out;
    out.mass = density * area;
    const float inv_area = 1.0f / area;
    cx *= inv_area;
    cy *= inv_area;
    const float mx = cx + sx, my = cy + sy;
    out.I = density * inertia;
    out.I += out.mass * ((mx * mx + my * my) - (cx * cx + cy * cy));
    // b2Body::ResetMassData: the centre through the mass and back.
    const float inv_mass = 1.0f / out.mass;
    out.center.Set((out.mass * mx) * inv_mass, (out.mass * my) * inv_mass);
    return out;
}

/// One Box2D world of a lunar lander episode. Not copyable or movable (Box2D holds pointers into it);
/// the environment keeps it behind a unique_ptr and makes a new one for every episode, as a new
/// Gymnasium environment would: a reused b2World recycles broad-phase proxy ids, which changes the
/// order in which simultaneous contacts are solved.
class world final : private b2ContactListener {
  public:
    /// Builds the ground from its smoothed heights, then the lander at bodies.lander, the force given
    /// (if any) applied to its centre, then legs[0] (Gymnasium's i = -1) and its joint, legs[1] and its
    /// joint. For reset(): created_bodies() and the two uniform(-1000, 1000) numbers of the force.
    world(const smooth_heights& smooth_y, const bodies& at, const std::optional<std::array<double, 2>>& force)
        : world_(b2Vec2(0.0f, static_cast<float>(k_gravity))) {
        world_.SetContactListener(this);

        b2BodyDef ground_def;
        ground_ = world_.CreateBody(&ground_def);
        b2EdgeShape bottom;
        bottom.SetTwoSided(b2Vec2(0.0f, 0.0f), b2Vec2(static_cast<float>(k_w), 0.0f));
        b2FixtureDef bottom_def; // Box2D's defaults: density 0, friction 0.2
        bottom_def.shape = &bottom;
        edges_[0] = ground_->CreateFixture(&bottom_def);
        for (std::size_t i = 0; i + 1 < k_chunks; ++i) {
            b2EdgeShape edge;
            edge.SetTwoSided(b2Vec2(static_cast<float>(chunk_x(i)), static_cast<float>(smooth_y[i])),
                             b2Vec2(static_cast<float>(chunk_x(i + 1)), static_cast<float>(smooth_y[i + 1])));
            b2FixtureDef def;
            def.shape = &edge;
            def.density = 0;
            def.friction = 0.1f;
            edges_[i + 1] = ground_->CreateFixture(&def);
        }

        const b2BodyDef lander_def = dynamic_def(at.lander);
        lander_ = world_.CreateBody(&lander_def);
        b2Vec2 hull[k_lander_poly.size()];
        for (std::size_t k = 0; k < k_lander_poly.size(); ++k)
            hull[k] = b2Vec2(static_cast<float>(k_lander_poly[k][0] / k_scale),
                             static_cast<float>(k_lander_poly[k][1] / k_scale));
        b2PolygonShape lander_shape;
        lander_shape.Set(hull, static_cast<int32>(k_lander_poly.size()));
        b2FixtureDef lander_fixture;
        lander_fixture.shape = &lander_shape;
        lander_fixture.density = 5.0f;
        lander_fixture.friction = 0.1f;
        lander_fixture.filter.categoryBits = 0x0010;
        lander_fixture.filter.maskBits = 0x001; // the ground only
        lander_fixture.restitution = 0.0f;
        lander_->CreateFixture(&lander_fixture);
        const b2MassData lander_mass = box2d_23_mass_data(lander_shape, lander_fixture.density);
        lander_->SetMassData(&lander_mass);
        // Velocities after the mass: Box2D moves the centre of mass to its place when the mass is set,
        // and a spinning body's centre velocity would change with it.
        set_velocity(lander_, at.lander);
        if (force)
            lander_->ApplyForceToCenter(b2Vec2(static_cast<float>((*force)[0]), static_cast<float>((*force)[1])), true);

        for (std::size_t k = 0; k < 2; ++k) {
            const int i = k == 0 ? -1 : +1;
            const b2BodyDef leg_def = dynamic_def(at.legs[k]);
            b2Body* leg = world_.CreateBody(&leg_def);
            b2PolygonShape box;
            box.SetAsBox(static_cast<float>(k_leg_w / k_scale), static_cast<float>(k_leg_h / k_scale));
            b2FixtureDef leg_fixture; // friction 0.2, Box2D's default
            leg_fixture.shape = &box;
            leg_fixture.density = 1.0f;
            leg_fixture.restitution = 0.0f;
            leg_fixture.filter.categoryBits = 0x0020;
            leg_fixture.filter.maskBits = 0x001;
            leg->CreateFixture(&leg_fixture);
            const b2MassData leg_mass = box2d_23_mass_data(box, leg_fixture.density);
            leg->SetMassData(&leg_mass);
            set_velocity(leg, at.legs[k]);

            b2RevoluteJointDef joint;
            joint.bodyA = lander_;
            joint.bodyB = leg;
            joint.localAnchorA.Set(0.0f, 0.0f);
            joint.localAnchorB.Set(static_cast<float>(i * k_leg_away / k_scale),
                                   static_cast<float>(k_leg_down / k_scale));
            joint.enableMotor = true;
            joint.enableLimit = true;
            joint.maxMotorTorque = static_cast<float>(k_leg_spring_torque);
            joint.motorSpeed = static_cast<float>(+0.3 * i); // low enough not to jump back into the sky
            joint.lowerAngle = static_cast<float>(i == -1 ? +0.9 - 0.5 : -0.9);
            joint.upperAngle = static_cast<float>(i == -1 ? +0.9 : -0.9 + 0.5);
            world_.CreateJoint(&joint);
            legs_[k] = leg;
        }
    }

    world(const world&) = delete;
    world& operator=(const world&) = delete;
    ~world() override { world_.SetContactListener(nullptr); }

    /// Applies an engine impulse to the lander (waking it), as Gymnasium's ApplyLinearImpulse.
    void apply(const impulse& push) {
        lander_->ApplyLinearImpulse(b2Vec2(static_cast<float>(push.ix), static_cast<float>(push.iy)),
                                    b2Vec2(static_cast<float>(push.px), static_cast<float>(push.py)), true);
    }

    /// One step of 1/50 s (180 velocity and 60 position iterations).
    void step() { world_.Step(static_cast<float>(1.0 / k_fps), k_velocity_iterations, k_position_iterations); }

    [[nodiscard]] body_state lander() const { return state_of(lander_); }
    [[nodiscard]] body_state leg(std::size_t k) const { return state_of(legs_[k]); }
    [[nodiscard]] bodies all_bodies() const { return {lander(), {leg(0), leg(1)}}; }
    [[nodiscard]] bool awake() const { return lander_->IsAwake(); }

    /// Set by any contact of the lander body beginning; never cleared.
    [[nodiscard]] bool game_over() const { return game_over_; }
    /// A leg's flag: set by every contact of the leg beginning, cleared by every one ending (not
    /// counted: a leg on two edges that leaves one reads false).
    [[nodiscard]] bool ground_contact(std::size_t k) const { return ground_contact_[k]; }
    void set_flags(bool game_over, bool contact0, bool contact1) {
        game_over_ = game_over;
        ground_contact_ = {contact0, contact1};
    }

    /// Puts the bodies at the given states (for a state restored in another build): positions, angles,
    /// velocities; contacts and joints keep what they had.
    void place(const bodies& at) {
        place_body(lander_, at.lander);
        for (std::size_t k = 0; k < 2; ++k) place_body(legs_[k], at.legs[k]);
    }

    /// The touching contacts between a body and the ground, sorted.
    [[nodiscard]] std::vector<touching_contact> touching() const {
        std::vector<touching_contact> out;
        for (const b2Contact* contact = world_.GetContactList(); contact != nullptr; contact = contact->GetNext()) {
            if (!contact->IsTouching()) continue;
            const b2Fixture* a = contact->GetFixtureA();
            const b2Fixture* b = contact->GetFixtureB();
            const int body = body_index(a->GetBody()) >= 0 ? body_index(a->GetBody()) : body_index(b->GetBody());
            const int edge = edge_index(a) >= 0 ? edge_index(a) : edge_index(b);
            if (body >= 0 && edge >= 0) out.push_back({body, edge});
        }
        std::sort(out.begin(), out.end());
        return out;
    }

    /// The Box2D body of the lander (0), legs[0] (1) or legs[1] (2), to read (mass, shape, joints).
    [[nodiscard]] const b2Body& body(int index) const {
        return *(index == 0 ? lander_ : legs_[static_cast<std::size_t>(index == 1 ? 0 : 1)]);
    }

  private:
    static b2BodyDef dynamic_def(const body_state& at) {
        b2BodyDef def;
        def.type = b2_dynamicBody;
        def.position.Set(at.x, at.y);
        def.angle = at.angle;
        return def;
    }

    static body_state state_of(const b2Body* body) {
        const b2Vec2& p = body->GetPosition();
        const b2Vec2& v = body->GetLinearVelocity();
        return {p.x, p.y, body->GetAngle(), v.x, v.y, body->GetAngularVelocity()};
    }

    static void set_velocity(b2Body* body, const body_state& at) {
        if (at.vx != 0 || at.vy != 0) body->SetLinearVelocity(b2Vec2(at.vx, at.vy));
        if (at.omega != 0) body->SetAngularVelocity(at.omega);
    }
    static void place_body(b2Body* body, const body_state& at) {
        body->SetTransform(b2Vec2(at.x, at.y), at.angle);
        body->SetLinearVelocity(b2Vec2(at.vx, at.vy));
        body->SetAngularVelocity(at.omega);
    }

    [[nodiscard]] int body_index(const b2Body* body) const {
        if (body == lander_) return 0;
        if (body == legs_[0]) return 1;
        if (body == legs_[1]) return 2;
        return -1;
    }
    [[nodiscard]] int edge_index(const b2Fixture* fixture) const {
        for (std::size_t i = 0; i < edges_.size(); ++i)
            if (edges_[i] == fixture) return static_cast<int>(i);
        return -1;
    }

    void BeginContact(b2Contact* contact) override {
        const b2Body* a = contact->GetFixtureA()->GetBody();
        const b2Body* b = contact->GetFixtureB()->GetBody();
        if (a == lander_ || b == lander_) game_over_ = true;
        for (std::size_t k = 0; k < 2; ++k)
            if (a == legs_[k] || b == legs_[k]) ground_contact_[k] = true;
    }
    void EndContact(b2Contact* contact) override {
        const b2Body* a = contact->GetFixtureA()->GetBody();
        const b2Body* b = contact->GetFixtureB()->GetBody();
        for (std::size_t k = 0; k < 2; ++k)
            if (a == legs_[k] || b == legs_[k]) ground_contact_[k] = false;
    }

    b2World world_;
    b2Body* ground_ = nullptr;
    b2Body* lander_ = nullptr;
    std::array<b2Body*, 2> legs_{};
    std::array<b2Fixture*, k_chunks> edges_{};
    bool game_over_ = false;
    std::array<bool, 2> ground_contact_{};
};

} // namespace gbrl::lunar
